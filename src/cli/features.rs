//! `gearbox_sim features`: our gear condition indicators on any CSV recording.
//!
//! The input needs a `t_s` column (uniformly sampled) and the signal column; the TSA-based
//! indicators need the tracked gear's shaft angle: a column of unwrapped angles in rad (the
//! `simulate` output has `driven_angle_rad` and `driver_angle_rad`), or, for recordings without
//! a tachometer, a constant shaft frequency (`--shaft-hz`). The file is streamed: memory stays
//! flat however long the recording.

use std::fs::File;
use std::io::Write;
use std::path::PathBuf;

use clap::{Args, ValueEnum};

use super::ConfigArgs;
use crate::physics::GearSide;
use crate::signal::{FeatureConfig, FeatureExtractor, FeatureSet, SignalError};

/// Output format.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum FeaturesFormat {
    /// `{"windows": [...]}`.
    Json,
    /// One row per window; vector features flattened into numbered columns.
    Csv,
}

/// Flags of `gearbox_sim features`.
#[derive(Debug, Args)]
pub struct FeaturesArgs {
    /// Input CSV with a header row and a `t_s` column.
    #[arg(long, value_name = "FILE")]
    input: PathBuf,
    /// The signal column (default: `sensor_driver_accel_y_mps2`, else `driver_accel_y_mps2`).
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
    Config(#[from] crate::config::ConfigError),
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
    #[error(transparent)]
    Io(#[from] std::io::Error),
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
        None => ["sensor_driver_accel_y_mps2", "driver_accel_y_mps2"]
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
    let mut windows: Vec<FeatureSet> = Vec::new();
    const CHUNK: usize = 4096;
    let flush = |extractor: &mut FeatureExtractor,
                 samples: &mut Vec<f64>,
                 angles: &mut Vec<f64>,
                 windows: &mut Vec<FeatureSet>|
     -> Result<(), FeaturesCommandError> {
        extractor
            .push_with(samples, angles, |w| windows.push(w))
            .map_err(|source| FeaturesCommandError::Signal {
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
                flush(ex, &mut samples, &mut angles, &mut windows)?;
            }
        }
    }
    let Some(mut ex) = extractor else {
        return Err(input_err(format!(
            "{row_count} samples: too few to establish the sample rate (at least 64 needed)"
        )));
    };
    flush(&mut ex, &mut samples, &mut angles, &mut windows)?;
    if windows.is_empty() {
        return Err(input_err(format!(
            "{} samples hold no complete window of {} samples ({} revolutions)",
            row_count,
            ex.window_len(),
            args.window_revolutions
        )));
    }
    write_windows(&windows, &signal_name, args.format, out)?;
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
    config: &crate::config::GearboxConfig,
    tracked: GearSide,
    sample_rate_hz: f64,
    start_s: f64,
) -> Result<FeatureExtractor, SignalError> {
    let other = match tracked {
        GearSide::Driver => GearSide::Driven,
        GearSide::Driven => GearSide::Driver,
    };
    let mesh_hz = config.operating.mesh_frequency_hz(&config.gears);
    let tracked_teeth = config.gears.teeth(tracked);
    let shaft_hz = args.shaft_hz.unwrap_or(mesh_hz / f64::from(tracked_teeth));
    let feature_config = FeatureConfig {
        sample_rate_hz,
        tracked_gear_teeth: tracked_teeth,
        other_gear_teeth: config.gears.teeth(other),
        nominal_tracked_shaft_frequency_hz: shaft_hz,
        window_revolutions: args.window_revolutions,
        ..FeatureConfig::default()
    };
    FeatureExtractor::new(feature_config, start_s)
}

fn write_windows(
    windows: &[FeatureSet],
    channel: &str,
    format: FeaturesFormat,
    out: &mut dyn Write,
) -> std::io::Result<()> {
    match format {
        FeaturesFormat::Json => {
            let doc = serde_json::json!({ "channel": channel, "windows": windows });
            serde_json::to_writer(&mut *out, &doc)?;
            writeln!(out)
        }
        FeaturesFormat::Csv => {
            let first = serde_json::to_value(&windows[0]).map_err(std::io::Error::other)?;
            let columns = flat_columns(&first);
            writeln!(
                out,
                "{}",
                columns
                    .iter()
                    .map(|(name, _)| name.as_str())
                    .collect::<Vec<_>>()
                    .join(",")
            )?;
            for w in windows {
                let value = serde_json::to_value(w).map_err(std::io::Error::other)?;
                let cells: Vec<String> = flat_columns(&value)
                    .into_iter()
                    .map(|(_, v)| match v {
                        serde_json::Value::Null => "nan".to_owned(),
                        other => other.to_string(),
                    })
                    .collect();
                writeln!(out, "{}", cells.join(","))?;
            }
            Ok(())
        }
    }
}

/// Scalar fields as they are, vector fields as `name_1`, `name_2`, ... (serde order).
fn flat_columns(value: &serde_json::Value) -> Vec<(String, serde_json::Value)> {
    let mut out = Vec::new();
    if let serde_json::Value::Object(map) = value {
        for (key, v) in map {
            match v {
                serde_json::Value::Array(items) => {
                    for (i, item) in items.iter().enumerate() {
                        out.push((format!("{key}_{}", i + 1), item.clone()));
                    }
                }
                other => out.push((key.clone(), other.clone())),
            }
        }
    }
    out
}
