//! `gearbox_sim features`: our gear condition indicators on any CSV recording.
//!
//! The input needs a `t_s` column (uniformly sampled) and the signal column; the TSA-based
//! indicators need the tracked gear's shaft angle: a column of unwrapped angles in rad (the
//! `simulate` output has `driven_angle_rad` and `driver_angle_rad`), or, for recordings without
//! a tachometer, a constant shaft frequency (`--shaft-hz`). The file is streamed and each
//! window is written as soon as it is computed: memory stays flat however long the recording.
//! (An input error found after the first windows ends the output early, with exit code 2.)

use std::fs::File;
use std::io::Write;
use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::ConfigArgs;
use super::error::{CommandError, ErrorKind, usage_if};
use gearbox_sim_core::physics::GearSide;
use gearbox_sim_core::signal::{FeatureConfig, FeatureExtractor, FeatureSet, SignalError};

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FeaturesFormat {
    /// `{"windows": [...]}`.
    Json,
    /// One row per window, columns in the field order of [`FeatureSet`]; vector features
    /// flattened into numbered columns.
    Csv,
}

/// Flags of `gearbox_sim features`.
#[derive(Debug, Args)]
pub struct FeaturesArgs {
    /// Input CSV with a header row and a `t_s` column.
    #[arg(long, value_name = "FILE")]
    input: PathBuf,
    /// The signal column (default: the first present of `sensor_driver_accel_y_mps2`,
    /// `driver_accel_y_mps2` (band-limited), `driver_point_accel_y_mps2`).
    #[arg(long, value_name = "NAME")]
    column: Option<String>,
    /// Output format.
    #[arg(long, value_enum, default_value_t = FeaturesFormat::Json)]
    format: FeaturesFormat,
    /// The gear whose shaft drives the TSA (default: the configured cracked gear).
    #[arg(long, value_name = "driver|driven")]
    tracked_gear: Option<String>,
    /// Column with the tracked gear's unwrapped shaft angle in rad
    /// (default: `<tracked gear>_angle_rad` when present).
    #[arg(long, value_name = "NAME")]
    angle_column: Option<String>,
    /// Constant shaft frequency of the tracked gear, Hz, for recordings without an angle column.
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    shaft_hz: Option<f64>,
    /// Window length in revolutions of the tracked gear.
    #[arg(long, value_name = "N", default_value_t = 32)]
    window_revolutions: u32,
    /// Gear geometry (teeth) and speed come from here.
    #[command(flatten)]
    config: ConfigArgs,
}

/// Errors of the features command.
#[derive(Debug, thiserror::Error)]
pub enum FeaturesCommandError {
    /// Bad configuration.
    #[error(transparent)]
    Config(#[from] gearbox_sim_core::config::ConfigError),
    /// A problem with the input file, naming it.
    #[error("{path}: {message}")]
    Input {
        /// The file.
        path: String,
        /// What is wrong.
        message: String,
    },
    /// A bad flag.
    #[error("{0}")]
    Flag(String),
    /// The feature layer rejected the data or its configuration.
    #[error("{path}: {source}")]
    Signal {
        /// The file.
        path: String,
        /// The cause.
        source: SignalError,
    },
    /// Writing the output failed.
    #[error("writing the output")]
    Io(#[from] std::io::Error),
}

/// Usage unless writing failed.
impl CommandError for FeaturesCommandError {
    fn kind(&self) -> ErrorKind {
        usage_if(!matches!(self, FeaturesCommandError::Io(_)))
    }
}

/// Runs the command.
pub fn run(args: &FeaturesArgs, out: &mut dyn Write) -> Result<(), FeaturesCommandError> {
    let config = args.config.load()?;
    let path = args.input.display().to_string();
    let input_err = |message: String| FeaturesCommandError::Input {
        path: path.clone(),
        message,
    };
    let tracked = match &args.tracked_gear {
        Some(text) => GearSide::parse(text).ok_or_else(|| {
            FeaturesCommandError::Flag(format!("--tracked-gear {text}: use driver or driven"))
        })?,
        None => config.crack.gear,
    };
    if let Some(f) = args.shaft_hz
        && !(f.is_finite() && f > 0.0)
    {
        return Err(FeaturesCommandError::Flag(format!(
            "--shaft-hz {f}: must be a positive frequency"
        )));
    }
    let file = File::open(&args.input).map_err(|e| input_err(e.to_string()))?;
    let mut reader = csv::ReaderBuilder::new().from_reader(std::io::BufReader::new(file));
    let headers = reader
        .headers()
        .map_err(|e| input_err(format!("cannot read the header row: {e}")))?
        .clone();
    let find = |name: &str| headers.iter().position(|h| h == name);
    let time_col = find("t_s").ok_or_else(|| input_err("no `t_s` column".into()))?;
    let signal_name = match &args.column {
        Some(name) => name.clone(),
        None => [
            "sensor_driver_accel_y_mps2",
            "driver_accel_y_mps2",
            "driver_point_accel_y_mps2",
        ]
        .into_iter()
        .find(|n| find(n).is_some())
        .ok_or_else(|| input_err("no default signal column; name one with --column".into()))?
        .to_owned(),
    };
    let signal_col =
        find(&signal_name).ok_or_else(|| input_err(format!("no column `{signal_name}`")))?;
    let default_angle = format!("{}_angle_rad", tracked.as_str());
    let angle_col = match (&args.angle_column, args.shaft_hz) {
        (Some(name), _) => {
            Some(find(name).ok_or_else(|| input_err(format!("no column `{name}`")))?)
        }
        (None, Some(_)) => None,
        (None, None) => Some(find(&default_angle).ok_or_else(|| {
            input_err(format!(
                "no `{default_angle}` column for the TSA; name one with --angle-column or give --shaft-hz"
            ))
        })?),
    };

    // Only the first rows' times are kept (to find the rate); memory stays flat.
    let mut head_times = Vec::with_capacity(64);
    let mut row_count = 0usize;
    let mut samples = Vec::new();
    let mut angles = Vec::new();
    let mut record = csv::StringRecord::new();
    let mut line = 1usize;
    let parse = |record: &csv::StringRecord, col: usize, line: usize, what: &str| {
        record
            .get(col)
            .and_then(|v| v.trim().parse::<f64>().ok())
            .ok_or_else(|| {
                input_err(format!(
                    "line {line}: `{what}` is not a number: {:?}",
                    record.get(col).unwrap_or("")
                ))
            })
    };
    // The sample rate comes from the first rows; later rows are checked against it.
    let mut extractor: Option<FeatureExtractor> = None;
    let mut sample_rate_hz = 0.0;
    let mut first_time = 0.0;
    // Each window's row is written as soon as it is computed.
    let mut writer = WindowWriter::new(args.format, &signal_name);
    const CHUNK: usize = 4096;
    let flush = |extractor: &mut FeatureExtractor,
                 samples: &mut Vec<f64>,
                 angles: &mut Vec<f64>,
                 writer: &mut WindowWriter,
                 out: &mut dyn Write|
     -> Result<(), FeaturesCommandError> {
        let mut written = Ok(());
        let pushed = extractor.push_with(samples, angles, |w| {
            if written.is_ok() {
                written = writer.write(&w, out);
            }
        });
        // A closed stdout ends the command before any complaint about the rest of the data.
        written?;
        pushed.map_err(|source| FeaturesCommandError::Signal {
            path: path.clone(),
            source,
        })?;
        samples.clear();
        angles.clear();
        Ok(())
    };
    loop {
        let more = reader
            .read_record(&mut record)
            .map_err(|e| input_err(format!("line {}: {e}", line + 1)))?;
        if !more {
            break;
        }
        line += 1;
        let t = parse(&record, time_col, line, "t_s")?;
        let x = parse(&record, signal_col, line, &signal_name)?;
        if head_times.len() < 64 {
            head_times.push(t);
        }
        row_count += 1;
        samples.push(x);
        if let Some(col) = angle_col {
            angles.push(parse(&record, col, line, "angle")?);
        }
        if extractor.is_none() && row_count == 64 {
            let (rate, start) = sample_rate(&head_times).map_err(input_err)?;
            sample_rate_hz = rate;
            first_time = start;
            if angle_col.is_none() {
                // Rows read before the rate was known get their angles now (all but this one).
                let f = args.shaft_hz.unwrap_or(0.0);
                angles.extend(
                    head_times[..head_times.len() - 1]
                        .iter()
                        .map(|t| std::f64::consts::TAU * f * (t - start)),
                );
            }
            extractor = Some(make_extractor(args, &config, tracked, rate, start).map_err(
                |source| FeaturesCommandError::Signal {
                    path: path.clone(),
                    source,
                },
            )?);
        }
        if let Some(ex) = extractor.as_mut() {
            let n = row_count - 1;
            let expected = first_time + n as f64 / sample_rate_hz;
            if (t - expected).abs() > 0.01 / sample_rate_hz + 1e-9 * t.abs() {
                return Err(input_err(format!(
                    "line {line}: t_s = {t} breaks the uniform sampling ({sample_rate_hz} Hz: expected {expected})"
                )));
            }
            if angle_col.is_none() {
                angles
                    .push(std::f64::consts::TAU * args.shaft_hz.unwrap_or(0.0) * (t - first_time));
            }
            if samples.len() >= CHUNK {
                flush(ex, &mut samples, &mut angles, &mut writer, out)?;
            }
        }
    }
    let Some(mut ex) = extractor else {
        return Err(input_err(format!(
            "{row_count} samples: too few to establish the sample rate (at least 64 needed)"
        )));
    };
    flush(&mut ex, &mut samples, &mut angles, &mut writer, out)?;
    if writer.windows() == 0 {
        return Err(input_err(format!(
            "{} samples hold no complete window of {} samples ({} revolutions)",
            row_count,
            ex.window_len(),
            args.window_revolutions
        )));
    }
    writer.finish(out)?;
    Ok(())
}

/// The sample rate and start time from the first rows (median spacing).
fn sample_rate(times: &[f64]) -> Result<(f64, f64), String> {
    let mut steps: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
    steps.sort_by(f64::total_cmp);
    let dt = steps[steps.len() / 2];
    if !(dt.is_finite() && dt > 0.0) {
        return Err("t_s does not increase".into());
    }
    Ok((1.0 / dt, times[0]))
}

fn make_extractor(
    args: &FeaturesArgs,
    config: &gearbox_sim_core::config::GearboxConfig,
    tracked: GearSide,
    sample_rate_hz: f64,
    start_s: f64,
) -> Result<FeatureExtractor, SignalError> {
    let mesh_hz = config.operating.mesh_frequency_hz(&config.gears);
    let tracked_teeth = config.gears.teeth(tracked);
    let shaft_hz = args.shaft_hz.unwrap_or(mesh_hz / f64::from(tracked_teeth));
    let feature_config = FeatureConfig {
        tracked_gear_teeth: tracked_teeth,
        other_gear_teeth: config.gears.teeth(tracked.other()),
        nominal_tracked_shaft_frequency_hz: shaft_hz,
        window_revolutions: args.window_revolutions,
        ..config.feature_config(sample_rate_hz)
    };
    FeatureExtractor::new(feature_config, start_s)
}

/// Writes feature windows as they come, so that memory stays flat however long the input.
///
/// JSON: one document `{"channel": ..., "windows": [...]}`, each window an object with its
/// keys sorted (serde_json's map order). CSV: a header row, then one row per window; the
/// columns follow the fields of [`FeatureSet`] in declaration order, vector fields flattened
/// into numbered columns (`name_1`, `name_2`, ...); a missing value (NaN) is `nan`.
#[derive(Debug)]
pub struct WindowWriter {
    format: FeaturesFormat,
    channel: String,
    windows: usize,
    /// The fields of [`FeatureSet`] in declaration order (CSV only; read from the first window).
    fields: Vec<String>,
}

impl WindowWriter {
    /// A writer for the signal column `channel`; nothing is written before the first window.
    pub fn new(format: FeaturesFormat, channel: &str) -> Self {
        Self {
            format,
            channel: channel.to_owned(),
            windows: 0,
            fields: Vec::new(),
        }
    }

    /// Windows written so far.
    pub fn windows(&self) -> usize {
        self.windows
    }

    /// Writes one window (the header or the document's opening first).
    pub fn write(&mut self, window: &FeatureSet, out: &mut dyn Write) -> std::io::Result<()> {
        let value = serde_json::to_value(window).map_err(std::io::Error::other)?;
        match self.format {
            FeaturesFormat::Json => {
                if self.windows == 0 {
                    write!(out, "{{\"channel\":")?;
                    serde_json::to_writer(&mut *out, &self.channel)?;
                    write!(out, ",\"windows\":[")?;
                } else {
                    write!(out, ",")?;
                }
                serde_json::to_writer(&mut *out, &value)?;
            }
            FeaturesFormat::Csv => {
                if self.windows == 0 {
                    self.fields = field_order(window)?;
                    let names: Vec<String> = self
                        .flat_cells(&value)
                        .into_iter()
                        .map(|(name, _)| name)
                        .collect();
                    writeln!(out, "{}", names.join(","))?;
                }
                let cells: Vec<String> = self
                    .flat_cells(&value)
                    .into_iter()
                    .map(|(_, v)| match v {
                        serde_json::Value::Null => "nan".to_owned(),
                        other => other.to_string(),
                    })
                    .collect();
                writeln!(out, "{}", cells.join(","))?;
            }
        }
        self.windows += 1;
        Ok(())
    }

    /// Ends the output (closes the JSON document); call after at least one window.
    pub fn finish(self, out: &mut dyn Write) -> std::io::Result<()> {
        match self.format {
            FeaturesFormat::Json => writeln!(out, "]}}"),
            FeaturesFormat::Csv => Ok(()),
        }
    }

    /// (column, value) pairs in field order, vector fields as `name_1`, `name_2`, ...
    fn flat_cells<'v>(&self, value: &'v serde_json::Value) -> Vec<(String, &'v serde_json::Value)> {
        let mut cells = Vec::new();
        for field in &self.fields {
            match value.get(field) {
                Some(serde_json::Value::Array(items)) => {
                    for (i, item) in items.iter().enumerate() {
                        cells.push((format!("{field}_{}", i + 1), item));
                    }
                }
                Some(other) => cells.push((field.clone(), other)),
                None => {}
            }
        }
        cells
    }
}

/// The field names of a struct in declaration order: serde serialises the fields in that order
/// (a `serde_json::Value` map would sort them), so the keys are read back from its JSON text.
fn field_order(value: &impl serde::Serialize) -> std::io::Result<Vec<String>> {
    struct Keys(Vec<String>);
    impl<'de> serde::Deserialize<'de> for Keys {
        fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
            struct Visitor;
            impl<'de> serde::de::Visitor<'de> for Visitor {
                type Value = Keys;
                fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                    f.write_str("a JSON object")
                }
                fn visit_map<A: serde::de::MapAccess<'de>>(
                    self,
                    mut map: A,
                ) -> Result<Keys, A::Error> {
                    let mut keys = Vec::new();
                    while let Some((key, serde::de::IgnoredAny)) = map.next_entry::<String, _>()? {
                        keys.push(key);
                    }
                    Ok(Keys(keys))
                }
            }
            deserializer.deserialize_map(Visitor)
        }
    }
    let text = serde_json::to_string(value).map_err(std::io::Error::other)?;
    let keys: Keys = serde_json::from_str(&text).map_err(std::io::Error::other)?;
    Ok(keys.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn window(start_s: f64) -> FeatureSet {
        FeatureSet {
            window_start_s: start_s,
            window_duration_s: 0.5,
            sample_count: 10,
            sample_rate_hz: 20.0,
            rms: 1.0,
            kurtosis: 3.0,
            crest_factor: 2.0,
            peak_to_peak: 4.0,
            skewness: 0.0,
            mesh_frequency_hz: 5.0,
            tracked_shaft_frequency_hz: 1.0,
            other_shaft_frequency_hz: 0.5,
            mesh_harmonic_amplitudes: vec![1.0, 2.0],
            sideband_amplitudes_tracked: vec![0.1, 0.2],
            sideband_amplitudes_other: vec![0.3, 0.4],
            sideband_energy_ratio: 0.1,
            fm0: 1.0,
            fm4: f64::NAN,
            m6a: 1.0,
            m8a: 1.0,
            na4: 1.0,
            nb4: 1.0,
            energy_ratio: 1.0,
            sideband_level_factor: 1.0,
            sideband_index: 1.0,
            envelope_tracked_shaft_amplitude: 1.0,
            tsa_revolutions: 1,
        }
    }

    /// A window's row is out as soon as the window is written, before the input ends.
    #[test]
    fn each_window_is_written_as_it_comes() {
        let mut writer = WindowWriter::new(FeaturesFormat::Csv, "x");
        let mut out = Vec::new();
        writer.write(&window(0.0), &mut out).unwrap();
        let text = String::from_utf8(out.clone()).unwrap();
        assert_eq!(text.lines().count(), 2, "header and the first row: {text}");
        writer.write(&window(0.5), &mut out).unwrap();
        writer.finish(&mut out).unwrap();
        assert_eq!(String::from_utf8(out).unwrap().lines().count(), 3);

        let mut writer = WindowWriter::new(FeaturesFormat::Json, "x");
        let mut out = Vec::new();
        writer.write(&window(0.0), &mut out).unwrap();
        assert!(out.starts_with(b"{\"channel\":\"x\",\"windows\":[{"));
        writer.write(&window(0.5), &mut out).unwrap();
        writer.finish(&mut out).unwrap();
        let doc: serde_json::Value = serde_json::from_slice(&out).unwrap();
        assert_eq!(doc["windows"].as_array().unwrap().len(), 2);
        assert_eq!(doc["windows"][1]["window_start_s"], 0.5);
    }

    /// Regression (issue 11): the CSV columns came in serde_json's sorted map order, not in the
    /// struct's; NaN is written `nan`.
    #[test]
    fn csv_columns_follow_the_struct_fields() {
        let mut writer = WindowWriter::new(FeaturesFormat::Csv, "x");
        let mut out = Vec::new();
        writer.write(&window(0.25), &mut out).unwrap();
        let text = String::from_utf8(out).unwrap();
        let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
        assert_eq!(
            header[..5],
            [
                "window_start_s",
                "window_duration_s",
                "sample_count",
                "sample_rate_hz",
                "rms"
            ]
        );
        assert_eq!(header.last(), Some(&"tsa_revolutions"));
        let harmonic = header
            .iter()
            .position(|h| *h == "mesh_harmonic_amplitudes_1")
            .unwrap();
        assert_eq!(header[harmonic + 1], "mesh_harmonic_amplitudes_2");
        let row: Vec<&str> = text.lines().nth(1).unwrap().split(',').collect();
        assert_eq!(row[0], "0.25");
        assert_eq!(row[harmonic], "1.0");
        assert_eq!(row[header.iter().position(|h| *h == "fm4").unwrap()], "nan");
    }
}
