//! `gearbox_sim fault-figures`: one figure per fault type (crack, spall, pitting, chip, missing
//! tooth, eccentricity) at the configured operating point: the mesh stiffness over a revolution
//! vs healthy and the housing accelerometer's spectrum around the mesh frequency vs healthy
//! (docs/design/faults.md, "Figures").
//!
//! Contract: writes into `--out DIR` (created if missing) `fault_<kind>.png` and `.svg`, their
//! data `fault_<kind>_stiffness.csv` and `fault_<kind>_spectrum.csv`, and the summary
//! `fault_signatures.csv` and `fault_signatures.json` (per case: stiffness loss, mesh line,
//! shaft-rate sidebands with the healthy values beside them, RMS and kurtosis of the fault's own
//! response). The files written are listed on stdout; progress goes to stderr. The same flags
//! give byte-identical CSV and JSON files, whatever the number of threads. Bad flags or values:
//! a message naming the flag, exit code 2, no files.

use std::io::Write;
use std::path::{Path, PathBuf};

use clap::Args;

use super::ConfigArgs;
use super::error::{CommandError, ErrorKind, usage_if};
use gearbox_sim_study::faults::{
    FaultFigureParams, FaultStudyError, fault_figures, fault_study, signature_table,
};
use gearbox_sim_study::plot::{PlotError, draw_figure};

/// Flags of `gearbox_sim fault-figures`.
#[derive(Debug, Args)]
pub struct FaultFiguresArgs {
    /// Directory to write the figures and tables into (created if missing).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    #[command(flatten)]
    config: ConfigArgs,
    /// Analysed record after the settling time, s (rounded to whole revolutions of both gears).
    #[arg(
        long,
        value_name = "T",
        default_value_t = 1.2,
        allow_negative_numbers = true
    )]
    duration_s: f64,
    /// Half width of the spectrum's band around the mesh frequency, Hz.
    #[arg(
        long,
        value_name = "HZ",
        default_value_t = 300.0,
        allow_negative_numbers = true
    )]
    band_hz: f64,
    /// Worker threads for the runs (0: one per core). Results do not depend on it.
    #[arg(long, value_name = "N", default_value_t = 0)]
    threads: usize,
}

/// Errors of the fault-figures command.
#[derive(Debug, thiserror::Error)]
pub enum FaultFiguresCommandError {
    /// Bad configuration.
    #[error(transparent)]
    Config(#[from] gearbox_sim_core::config::ConfigError),
    /// A flag value is not acceptable.
    #[error("{flag} {value}: {reason}")]
    Flag {
        /// The flag.
        flag: &'static str,
        /// Its value.
        value: f64,
        /// Why.
        reason: &'static str,
    },
    /// The study failed.
    #[error(transparent)]
    Study(#[from] FaultStudyError),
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

/// Usage when a flag or the configuration is at fault.
impl CommandError for FaultFiguresCommandError {
    fn kind(&self) -> ErrorKind {
        usage_if(matches!(self, Self::Config(_) | Self::Flag { .. }))
    }
}

/// Runs the command.
pub fn run(args: &FaultFiguresArgs, out: &mut dyn Write) -> Result<(), FaultFiguresCommandError> {
    let config = args.config.load()?;
    let params = FaultFigureParams {
        duration_s: args.duration_s,
        band_hz: args.band_hz,
        threads: args.threads,
        ..FaultFigureParams::default()
    };
    let checks = [
        (
            "--duration-s",
            args.duration_s,
            args.duration_s > 0.0 && args.duration_s <= 60.0,
            "must be in (0, 60] s",
        ),
        (
            "--band-hz",
            args.band_hz,
            args.band_hz > 0.0,
            "must be a positive number of Hz",
        ),
    ];
    for (flag, value, ok, reason) in checks {
        if !(value.is_finite() && ok) {
            return Err(FaultFiguresCommandError::Flag {
                flag,
                value,
                reason,
            });
        }
    }
    eprintln!(
        "gearbox_sim: fault-figures: healthy and 6 fault cases, {} s each after {} s settling",
        params.duration_s, config.simulation.settling_time_s
    );
    let study = fault_study(&config, &params)?;
    let dir = &args.out;
    std::fs::create_dir_all(dir).map_err(|source| FaultFiguresCommandError::Write {
        path: dir.display().to_string(),
        source,
    })?;
    let mut written = Vec::new();
    for figure in fault_figures(&study) {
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
    let summary = signature_table(&study);
    write_file(&dir.join(&summary.file_name), &mut written, |out| {
        summary.write_csv(out)
    })?;
    write_file(&dir.join("fault_signatures.json"), &mut written, |out| {
        serde_json::to_writer_pretty(&mut *out, &study)?;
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
) -> Result<(), FaultFiguresCommandError> {
    super::output_file::write_recorded(path, written, body)
        .map_err(|(path, source)| FaultFiguresCommandError::Write { path, source })
}
