//! Writing the files of a command that makes several (figures, tables, JSON): buffered, the
//! path recorded for the command's listing, an I/O error returned with the file it concerns.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Writes `path` through `body` and appends it to `written`; on error, the file's path (as
/// text) and the I/O error, for the command's own `Write { path, source }` variant.
pub fn write_recorded(
    path: &Path,
    written: &mut Vec<PathBuf>,
    body: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), (String, std::io::Error)> {
    let wrap = |source| (path.display().to_string(), source);
    let mut file = std::io::BufWriter::new(std::fs::File::create(path).map_err(wrap)?);
    body(&mut file).map_err(wrap)?;
    file.flush().map_err(wrap)?;
    written.push(path.to_owned());
    Ok(())
}
