//! `gearbox_sim bag repair DIR`: restores a readable bag from one whose writer was killed.
//!
//! Contract: the report goes to stdout as `key: value` lines (`status`, `mcap`,
//! `original_bytes`, `recovered`, one `topic` line per topic, one `file` line per MCAP file
//! with what was done with it, `discarded_tail_bytes`, `stop_reason`). Exit codes: 0 the bag
//! is readable (repaired; or it was complete: files kept, metadata.yaml written; or rewritten
//! with `--bag-version`); 2 `DIR` is not a bag that can be repaired (missing, no `.mcap`,
//! several that are not one split bag's `<bag>_<i>.mcap`, not MCAP, a complete file whose
//! summary does not read, a cut file that is not the last); 1 an I/O failure while rewriting.

use std::io::Write;
use std::path::PathBuf;

use clap::{Args, Subcommand};

use super::error::{CommandError, ErrorKind, usage_if};
use gearbox_sim_ros::recording::{
    BagConfig, BagError, FileRepair, MetadataVersion, repair, repair_with,
};

/// Flags of `gearbox_sim bag`.
#[derive(Debug, Args)]
pub struct BagArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: BagCommand,
}

/// The bag subcommands.
#[derive(Debug, Subcommand)]
pub enum BagCommand {
    /// Restore a bag whose writer was killed: rewrite the complete chunks of its cut (last)
    /// file into a closed MCAP (summary, statistics), keep its complete files, write
    /// metadata.yaml.
    Repair(RepairArgs),
}

/// Flags of `gearbox_sim bag repair`.
#[derive(Debug, Args)]
pub struct RepairArgs {
    /// The bag directory (one `.mcap` file, or a split bag's `<bag>_0.mcap`, `<bag>_1.mcap`, ...).
    #[arg(value_name = "DIR")]
    pub dir: PathBuf,
    /// metadata.yaml version to write, 8 or 9 (default: the one the bag's channels show); a
    /// bag of one file is rewritten in it, a split bag must already have it.
    #[arg(long, value_name = "8|9")]
    pub bag_version: Option<u32>,
}

/// Errors of the bag command.
#[derive(Debug, thiserror::Error)]
pub enum BagCommandError {
    /// `--bag-version` is neither 8 nor 9.
    #[error("--bag-version {0}: must be 8 or 9")]
    Version(u32),
    /// The directory does not exist.
    #[error("{0}: no such bag directory")]
    NoDirectory(PathBuf),
    /// Repair failed.
    #[error(transparent)]
    Bag(#[from] BagError),
    /// Writing the report failed.
    #[error("writing the output")]
    Io(#[from] std::io::Error),
}

/// Usage when the user named something that is not a bag.
impl CommandError for BagCommandError {
    fn kind(&self) -> ErrorKind {
        usage_if(matches!(
            self,
            BagCommandError::Version(_)
                | BagCommandError::NoDirectory(_)
                | BagCommandError::Bag(
                    BagError::McapFileCount { .. }
                        | BagError::NotMcap { .. }
                        | BagError::SplitBag { .. }
                        | BagError::Unreadable { .. }
                )
        ))
    }
}

/// Parses `--bag-version`.
pub fn metadata_version(number: u32) -> Option<MetadataVersion> {
    match number {
        8 => Some(MetadataVersion::V8),
        9 => Some(MetadataVersion::V9),
        _ => None,
    }
}

/// Runs the command.
pub fn run(args: &BagArgs, out: &mut dyn Write) -> Result<(), BagCommandError> {
    match &args.command {
        BagCommand::Repair(repair_args) => run_repair(repair_args, out),
    }
}

fn run_repair(args: &RepairArgs, out: &mut dyn Write) -> Result<(), BagCommandError> {
    let version = match args.bag_version {
        Some(n) => Some(metadata_version(n).ok_or(BagCommandError::Version(n))?),
        None => None,
    };
    if !args.dir.is_dir() {
        return Err(BagCommandError::NoDirectory(args.dir.clone()));
    }
    let report = match version {
        Some(metadata_version) => repair_with(
            &args.dir,
            &BagConfig {
                metadata_version,
                ..BagConfig::default()
            },
        )?,
        None => repair(&args.dir)?,
    };
    let status = if !report.was_complete {
        "repaired"
    } else if report
        .files
        .iter()
        .any(|f| f.action == FileRepair::Rewritten)
    {
        "complete (rewritten)"
    } else {
        "complete"
    };
    writeln!(out, "status: {status}")?;
    writeln!(out, "mcap: {}", report.mcap_path.display())?;
    writeln!(out, "original_bytes: {}", report.original_bytes)?;
    writeln!(out, "recovered: {} messages", report.recovered_messages)?;
    for (topic, count) in &report.recovered_per_topic {
        writeln!(out, "topic: {topic} {count}")?;
    }
    for file in &report.files {
        let name = file.path.file_name().unwrap_or(file.path.as_os_str());
        writeln!(
            out,
            "file: {} {} {} messages",
            name.to_string_lossy(),
            file.action.name(),
            file.message_count
        )?;
    }
    writeln!(out, "discarded_tail_bytes: {}", report.discarded_tail_bytes)?;
    writeln!(
        out,
        "stop_reason: {}",
        report.stop_reason.as_deref().unwrap_or("none")
    )?;
    Ok(())
}
