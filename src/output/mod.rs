//! Output sinks: CSV, PNG plots, metric tables and JSON. A regular file is written to a
//! temporary file beside it and renamed into place, so a failed run leaves no half-written
//! file; a device, FIFO or `-` (stdout) is written in place once the output is complete, and
//! never replaced (see [`Dest`]).

pub mod blueprint;
pub mod compare;
pub mod csv;
pub mod decimate;
pub mod design;
pub mod drawing;
pub mod explain;
pub mod fmu;
pub mod handling;
pub mod json;
pub mod junit;
pub mod kc;
pub mod palette;
pub mod plot;
pub mod rerun;
pub mod shard;
pub mod sweep;
pub mod table;
pub mod units;
pub mod work_precision;

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// Where an output named `path` goes, decided before anything is written.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Dest {
    /// `-`: standard output.
    Stdout,
    /// A regular file or a new path (a symlink resolved to its target, so the link stays):
    /// written to a temporary file beside it and renamed into place.
    Replace(PathBuf),
    /// A device, FIFO or socket (or a link to one, or a dangling link): opened and written in
    /// place, never replaced.
    InPlace(PathBuf),
}

/// Decide where `path` goes: `-` is stdout; a directory, or a file this process has read as
/// an input, is refused.
pub fn dest(path: &Path) -> Result<Dest> {
    if path.as_os_str() == "-" {
        return Ok(Dest::Stdout);
    }
    if crate::inputs::was_read(path) {
        return Err(Error::output(path, "is one of this run's input files"));
    }
    // A process's own streams (/dev/stdout, /proc/self/fd/1 …) are written in place even
    // when they resolve to a regular file: renaming over it would leave the stream writing
    // into an unlinked file.
    let stream = path.starts_with("/dev") || path.starts_with("/proc");
    match std::fs::metadata(path) {
        Ok(m) if m.is_dir() => Err(Error::output(path, "is a directory")),
        Ok(_) if stream => Ok(Dest::InPlace(path.to_path_buf())),
        Ok(m) if m.is_file() => {
            let real = std::fs::canonicalize(path).map_err(|e| Error::output(path, e))?;
            Ok(Dest::Replace(real))
        }
        Ok(_) => Ok(Dest::InPlace(path.to_path_buf())),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            if std::fs::symlink_metadata(path).is_ok() {
                Ok(Dest::InPlace(path.to_path_buf()))
            } else {
                Ok(Dest::Replace(path.to_path_buf()))
            }
        }
        Err(e) => Err(Error::output(path, e)),
    }
}

/// An output being written: a temporary file that [`Staged::publish`] moves (or copies) to
/// its destination, so a failed run leaves no half-written file.
pub struct Staged {
    tmp: tempfile::NamedTempFile,
    dest: Dest,
    /// The name the user gave, for messages.
    named: PathBuf,
}

impl Staged {
    /// The temporary file to write (encoders that need a path use it).
    pub fn path(&self) -> &Path {
        self.tmp.path()
    }

    /// The temporary file, open for writing.
    pub fn file_mut(&mut self) -> &mut std::fs::File {
        self.tmp.as_file_mut()
    }

    /// Move the finished output to its destination: renamed over a regular file, copied into
    /// a device, FIFO or stdout.
    pub fn publish(self) -> Result<()> {
        let named = self.named;
        match self.dest {
            Dest::Replace(real) => {
                #[cfg(unix)]
                {
                    use std::os::unix::fs::PermissionsExt;
                    let _ = std::fs::set_permissions(
                        self.tmp.path(),
                        std::fs::Permissions::from_mode(0o644),
                    );
                }
                self.tmp
                    .persist(&real)
                    .map_err(|e| Error::output(&named, e.error))?;
            }
            Dest::InPlace(p) => {
                let out = std::fs::OpenOptions::new()
                    .write(true)
                    .create(true)
                    .truncate(true)
                    .open(&p)
                    .map_err(|e| Error::output(&named, e))?;
                copy_into(self.tmp.path(), out, &named)?;
            }
            Dest::Stdout => copy_into(self.tmp.path(), std::io::stdout().lock(), &named)?,
        }
        Ok(())
    }
}

/// Copy the finished file `from` into `out` (a device, FIFO or stdout), for output `named`.
fn copy_into(from: &Path, mut out: impl Write, named: &Path) -> Result<()> {
    let mut src = std::fs::File::open(from).map_err(|e| Error::output(named, e))?;
    std::io::copy(&mut src, &mut out).map_err(|e| Error::output(named, e))?;
    out.flush().map_err(|e| Error::output(named, e))
}

/// Start writing the output `path`, in a temporary file with `suffix` (some encoders choose
/// the format by it): beside the target when it will be renamed there, else in the system's
/// temporary folder.
pub fn stage(path: &Path, suffix: &str) -> Result<Staged> {
    let dest = dest(path)?;
    let dir = match &dest {
        Dest::Replace(real) => match real.parent() {
            Some(d) if !d.as_os_str().is_empty() => d.to_path_buf(),
            _ => PathBuf::from("."),
        },
        _ => std::env::temp_dir(),
    };
    let tmp = tempfile::Builder::new()
        .prefix(".wishbone-")
        .suffix(suffix)
        .tempfile_in(dir)
        .map_err(|e| Error::output(path, e))?;
    Ok(Staged {
        tmp,
        dest,
        named: path.to_path_buf(),
    })
}

/// Write an output: `fill` writes to a temporary file, which reaches `path` only when it
/// succeeds (see [`Dest`] for what `path` may be).
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<()> {
    let mut staged = stage(path, "")?;
    {
        let mut w = std::io::BufWriter::new(staged.file_mut());
        fill(&mut w).map_err(|e| Error::output(path, e))?;
        w.flush().map_err(|e| Error::output(path, e))?;
    }
    staged.publish()
}

/// Check that the output `path` can be written (before a long run), without leaving
/// anything behind.
pub fn check_writable(path: &Path) -> Result<()> {
    match dest(path)? {
        // A stream or device is opened when the output is complete.
        Dest::Stdout | Dest::InPlace(_) => Ok(()),
        Dest::Replace(_) => stage(path, "").map(|_| ()),
    }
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
