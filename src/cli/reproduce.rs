//! `gearbox_sim reproduce`: the seed paper's Figures 7-14 regenerated with the corrected model.
//!
//! Contract: writes into `--out DIR` (created if missing) each figure as `.png` and `.svg` with
//! its data as `.csv`, plus `reproduction.csv` (one row per simulated depth,
//! [`gearbox_sim_study::figures::SUMMARY_COLUMNS`])
//! and `reproduction.json` (settings and the paper's claims, each with the criterion applied,
//! whether it holds and the numbers). The files written are listed on stdout, one per line;
//! progress goes to stderr. The same flags give byte-identical CSV and JSON files, whatever the
//! number of threads. Bad flags or values: a message naming the flag, exit code 2, no files.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;

use super::error::{CommandError, ErrorKind, usage_if};
use gearbox_sim_core::config::{GearboxConfig, ParamValue, ValueSource};
use gearbox_sim_study::figures::{claims_document, figures, summary_table};
use gearbox_sim_study::housing::{HousingStudyParams, IndicatorThresholds};
use gearbox_sim_study::plot::{PlotError, draw_figure};
use gearbox_sim_study::reproduction::{
    PAPER_DEPTHS_MM, ReproductionError, ReproductionParams, grid, reproduce,
};

/// Flags of `gearbox_sim reproduce`.
#[derive(Debug, Args)]
pub struct ReproduceArgs {
    /// Directory to write the figures and tables into (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Crack depths of Figures 7-10, mm (comma-separated).
    #[arg(long, value_name = "Q,...", value_delimiter = ',', allow_negative_numbers = true,
          default_values_t = PAPER_DEPTHS_MM.to_vec())]
    depths_mm: Vec<f64>,
    /// Step of the finer depth grid of Figures 9 and 14, mm (the --depths-mm are added to it).
    #[arg(
        long,
        value_name = "Q",
        default_value_t = 0.1,
        allow_negative_numbers = true
    )]
    trend_step_mm: f64,
    /// Deepest crack of the finer depth grid, mm.
    #[arg(
        long,
        value_name = "Q",
        default_value_t = 2.8,
        allow_negative_numbers = true
    )]
    trend_max_mm: f64,
    /// Crack depth whose spectrum is compared with the healthy one (Figures 12-13), mm.
    #[arg(
        long,
        value_name = "Q",
        default_value_t = 1.2,
        allow_negative_numbers = true
    )]
    spectrum_depth_mm: f64,
    /// Analysed record after the settling time, s: a whole number of revolutions of the
    /// cracked gear (0.8 s = 32 revolutions, 1.25 Hz bins).
    #[arg(
        long,
        value_name = "T",
        default_value_t = 0.8,
        allow_negative_numbers = true
    )]
    duration_s: f64,
    /// Settling time before the analysed record, s (overrides the file; default 0.2).
    #[arg(long, value_name = "T", allow_negative_numbers = true)]
    settling_s: Option<f64>,
    /// Driver-angle step of the stiffness curves, degrees.
    #[arg(
        long,
        value_name = "D",
        default_value_t = 0.05,
        allow_negative_numbers = true
    )]
    stiffness_step_deg: f64,
    /// Feature windows per crack depth in the housing study (0 skips the housing study).
    #[arg(long, value_name = "N", default_value_t = 4)]
    housing_windows: usize,
    /// Healthy run of the housing study for the window-to-window spread of FM4 and NA4, s
    /// (0 skips it).
    #[arg(
        long,
        value_name = "T",
        default_value_t = 60.0,
        allow_negative_numbers = true
    )]
    healthy_run_s: f64,
    /// Worker threads for the dynamics runs (0: one per core). Results do not depend on it.
    #[arg(long, value_name = "N", default_value_t = 0)]
    threads: usize,
    /// ROS 2 params file (the node's format); the built-in defaults apply without one.
    #[arg(long, value_name = "FILE")]
    params_file: Option<PathBuf>,
    /// Fully qualified node name whose sections of the params file apply.
    #[arg(long, value_name = "NAME", default_value = gearbox_sim_core::config::DEFAULT_NODE_NAME)]
    node_name: String,
}

/// Errors of the reproduce command.
#[derive(Debug, thiserror::Error)]
pub enum ReproduceCommandError {
    /// Bad configuration.
    #[error(transparent)]
    Config(#[from] gearbox_sim_core::config::ConfigError),
    /// A flag value is not acceptable.
    #[error("{flag} {value}: {reason}")]
    Flag {
        /// The flag.
        flag: &'static str,
        /// Its value.
        value: String,
        /// Why.
        reason: String,
    },
    /// The study failed (a setting the flags could not catch, or the physics).
    #[error(transparent)]
    Study(#[from] ReproductionError),
    /// A figure could not be drawn.
    #[error(transparent)]
    Plot(#[from] PlotError),
    /// A table could not be written.
    #[error("writing {path}: {source}")]
    Write {
        /// The file.
        path: String,
        /// The I/O error.
        #[source]
        source: std::io::Error,
    },
    /// The file list could not be written to stdout.
    #[error("writing the output")]
    Io(#[from] std::io::Error),
}

/// Usage when a flag, the configuration or a study setting is at fault.
impl CommandError for ReproduceCommandError {
    fn kind(&self) -> ErrorKind {
        usage_if(matches!(
            self,
            Self::Config(_) | Self::Flag { .. } | Self::Study(ReproductionError::Invalid { .. })
        ))
    }
}

fn flag_error(
    flag: &'static str,
    value: impl std::fmt::Display,
    reason: &str,
) -> ReproduceCommandError {
    ReproduceCommandError::Flag {
        flag,
        value: value.to_string(),
        reason: reason.to_owned(),
    }
}

/// The validated inputs of a run.
#[derive(Debug, Clone)]
pub struct ReproducePlan {
    /// The configuration (crack shape and gear from it; its depth is varied).
    pub config: GearboxConfig,
    /// The study settings.
    pub params: ReproductionParams,
}

/// Turns the flags into a validated configuration and study settings (no work done yet).
pub fn plan(args: &ReproduceArgs) -> Result<ReproducePlan, ReproduceCommandError> {
    let mut config = GearboxConfig::load(args.params_file.as_deref(), &args.node_name)?;
    if let Some(settling) = args.settling_s {
        config.apply(
            "simulation.settling_time_s",
            &ParamValue::Double(settling),
            &ValueSource::CommandLine,
        )?;
        config.validate_from(&ValueSource::CommandLine)?;
    }
    let mm = |flag: &'static str, v: f64| {
        if v.is_finite() && v >= 0.0 {
            Ok(v * 1e-3)
        } else {
            Err(flag_error(
                flag,
                v,
                "must be a finite non-negative depth in mm",
            ))
        }
    };
    if args.depths_mm.is_empty() {
        return Err(flag_error("--depths-mm", "''", "give at least one depth"));
    }
    let paper_depths_m = args
        .depths_mm
        .iter()
        .map(|&d| mm("--depths-mm", d))
        .collect::<Result<Vec<_>, _>>()?;
    let step = mm("--trend-step-mm", args.trend_step_mm)?;
    let top = mm("--trend-max-mm", args.trend_max_mm)?;
    if step <= 0.0 || top / step > 1000.0 {
        return Err(flag_error(
            "--trend-step-mm",
            args.trend_step_mm,
            "must be positive and give at most 1000 depths up to --trend-max-mm",
        ));
    }
    let spectrum_depth_m = mm("--spectrum-depth-mm", args.spectrum_depth_mm)?;
    let params = ReproductionParams {
        paper_depths_m,
        trend_depths_m: grid(0.0, top, step, true)
            .into_iter()
            // The grid's float noise (i * step) is far below a nanometre; keep tidy values.
            .map(|d| (d * 1e10).round() / 1e10)
            .collect(),
        spectrum_depth_m,
        duration_s: args.duration_s,
        stiffness_step_deg: args.stiffness_step_deg,
        threads: args.threads,
        housing: (args.housing_windows > 0).then(|| {
            let node = gearbox_sim_ros::topics::DiagnosticThresholds::default();
            HousingStudyParams {
                windows: args.housing_windows,
                healthy_run_s: args.healthy_run_s,
                node_thresholds: Some(IndicatorThresholds {
                    fm4_warn: node.fm4_warn,
                    fm4_error: node.fm4_error,
                    na4_warn: node.na4_warn,
                    na4_error: node.na4_error,
                }),
                ..HousingStudyParams::default()
            }
        }),
        ..ReproductionParams::default()
    };
    if !(args.healthy_run_s.is_finite() && (0.0..=3600.0).contains(&args.healthy_run_s)) {
        return Err(flag_error(
            "--healthy-run-s",
            args.healthy_run_s,
            "must be in [0, 3600] s",
        ));
    }
    params.validate(&config).map_err(|e| match e {
        ReproductionError::Invalid {
            field,
            value,
            reason,
        } => {
            let flag = match field {
                "paper_depths_m" => "--depths-mm",
                "trend_depths_m" => "--trend-max-mm",
                "spectrum_depth_m" => "--spectrum-depth-mm",
                "duration_s" => "--duration-s",
                "stiffness_step_deg" => "--stiffness-step-deg",
                _ => field,
            };
            flag_error(flag, value, &reason)
        }
        other => ReproduceCommandError::Study(other),
    })?;
    Ok(ReproducePlan { config, params })
}

/// Runs the command: the study, then its figures (pictures and tables), the summary table
/// and the claims, listed on `out` in the order written.
pub fn run(args: &ReproduceArgs, out: &mut dyn Write) -> Result<(), ReproduceCommandError> {
    let plan = plan(args)?;
    let depths = plan.params.all_depths_m().len();
    eprintln!(
        "gearbox_sim: reproduce: {depths} crack depths, {} s each after {} s settling{}",
        plan.params.duration_s,
        plan.config.simulation.settling_time_s,
        plan.params
            .housing
            .as_ref()
            .map_or(String::new(), |h| format!(
                "; housing study: {} feature windows per depth, healthy run {} s",
                h.windows, h.healthy_run_s
            ))
    );
    let study = reproduce(&plan.config, &plan.params)?;
    let dir = &args.out;
    std::fs::create_dir_all(dir).map_err(|source| ReproduceCommandError::Write {
        path: dir.display().to_string(),
        source,
    })?;
    let mut written = Vec::new();
    for figure in figures(&study, &plan.config) {
        for ext in ["png", "svg"] {
            let path = dir.join(format!("{}.{ext}", figure.stem));
            draw_figure(&path, &figure)?;
            written.push(path);
        }
        for table in &figure.tables {
            write_file(&dir.join(&table.file_name), &mut written, |out| {
                table.write_csv(out)
            })?;
        }
    }
    let summary = summary_table(&study);
    write_file(&dir.join(&summary.file_name), &mut written, |out| {
        summary.write_csv(out)
    })?;
    let claims = claims_document(&study, &plan.config);
    write_file(&dir.join("reproduction.json"), &mut written, |out| {
        serde_json::to_writer_pretty(&mut *out, &claims)?;
        writeln!(out)
    })?;
    for path in written {
        writeln!(out, "{}", path.display())?;
    }
    out.flush()?;
    Ok(())
}

fn write_file(
    path: &Path,
    written: &mut Vec<PathBuf>,
    body: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), ReproduceCommandError> {
    super::output_file::write_recorded(path, written, body)
        .map_err(|(path, source)| ReproduceCommandError::Write { path, source })
}
