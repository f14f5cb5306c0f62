//! Files a run writes and reads back, safely: a file is written only where nothing but a
//! file (or nothing) is, never through a symbolic link, and what is read back (a run's
//! `summary.json`) is a regular file of bounded size.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::Path;

/// Largest `summary.json` read back (a summary is a few KB).
pub const MAX_SUMMARY_BYTES: u64 = 1 << 20;

/// A new file at `path`, replacing a file or a symbolic link there (the link itself, not
/// what it points to); anything else there (a folder, a FIFO, a device) is an error. The
/// file is created exclusively, so a link made in between is refused, not followed.
pub fn create(path: &Path) -> Result<File, String> {
    clear(path)?;
    OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Writes `bytes` to a new file at `path` (see [`create`]).
pub fn write(path: &Path, bytes: &[u8]) -> Result<(), String> {
    let mut f = create(path)?;
    f.write_all(bytes).map_err(|e| format!("cannot write {}: {e}", path.display()))
}

/// Makes room for a new file at `path`: a file or a symbolic link there is removed (the
/// link, not its target), so that what is written next is a new file; anything else there is
/// an error. The figures, which another library writes, are made so.
pub fn clear(path: &Path) -> Result<(), String> {
    let shown = path.display();
    match std::fs::symlink_metadata(path) {
        Ok(m) if m.is_file() || m.file_type().is_symlink() => {
            std::fs::remove_file(path).map_err(|e| format!("cannot replace {shown}: {e}"))
        }
        Ok(_) => Err(format!("cannot write {shown}: something other than a file is there")),
        Err(_) => Ok(()),
    }
}

/// The text of a run's `summary.json`: a regular file of at most [`MAX_SUMMARY_BYTES`], read
/// as model files are (a FIFO or a device is refused before it is opened for reading).
pub fn read_summary(path: &Path) -> Result<String, String> {
    let shown = path.display();
    let meta = std::fs::metadata(path).map_err(|e| format!("{shown}: {e}"))?;
    if !meta.is_file() {
        return Err(format!("{shown}: not a regular file"));
    }
    if meta.len() > MAX_SUMMARY_BYTES {
        return Err(format!("{shown}: {} bytes, larger than {MAX_SUMMARY_BYTES}", meta.len()));
    }
    let mut text = String::new();
    use std::io::Read;
    File::open(path)
        .and_then(|f| f.take(MAX_SUMMARY_BYTES + 1).read_to_string(&mut text))
        .map_err(|e| format!("{shown}: {e}"))?;
    Ok(text)
}
