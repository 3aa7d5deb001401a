//! Output sinks: CSV, PNG plots, metric tables and JSON. Files are written to a temporary
//! file beside the target and renamed into place, so a failed run leaves no half-written file.

pub mod blueprint;
pub mod csv;
pub mod drawing;
pub mod json;
pub mod plot;
pub mod rerun_sink;
pub mod sweep;
pub mod table;

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};

/// A temporary file in the folder of `path` (so that it can be renamed into place), with
/// `suffix` (some encoders choose the format by it).
pub fn temp_beside(path: &Path, suffix: &str) -> Result<tempfile::NamedTempFile> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    tempfile::Builder::new()
        .prefix(".wishbone-")
        .suffix(suffix)
        .tempfile_in(dir)
        .map_err(|e| Error::output(path, e))
}

/// Write a file atomically: `fill` writes to a temporary file in the same folder, which is
/// renamed to `path` only when it succeeds.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let mut tmp = temp_beside(path, "")?;
    {
        let mut w = std::io::BufWriter::new(tmp.as_file_mut());
        fill(&mut w).map_err(|e| Error::output(path, e))?;
        w.flush().map_err(|e| Error::output(path, e))?;
    }
    publish(tmp, path)
}

/// Give a finished temporary file ordinary permissions and rename it into place.
pub fn publish(tmp: tempfile::NamedTempFile, path: &Path) -> Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = std::fs::set_permissions(tmp.path(), std::fs::Permissions::from_mode(0o644));
    }
    tmp.persist(path)
        .map_err(|e| Error::output(path, e.error))?;
    Ok(())
}

/// Check that a file can be created at `path` (before a long run), without leaving it behind.
pub fn check_writable(path: &Path) -> Result<()> {
    if path.is_dir() {
        return Err(Error::output(path, "is a directory"));
    }
    temp_beside(path, "").map(|_| ())
}

/// Format a number with `sig` significant digits for tables.
pub fn fmt_num(v: f64, sig: usize) -> String {
    if v == 0.0 {
        return "0".into();
    }
    if !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-3..6).contains(&mag) {
        return format!("{:.*e}", sig.saturating_sub(1), v);
    }
    let dec = (sig as i32 - 1 - mag).max(0) as usize;
    format!("{v:.dec$}")
}
