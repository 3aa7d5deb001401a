//! The files this process has read as inputs (scenes, URDFs, car files, sweep parts), so that
//! no output is written over one. A leaf: readers note, writers ask.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

static READ: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());
/// Every read in order (resolved paths, repeats kept), for [`reads_since`].
static LOG: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

/// Read a file as an input (and remember it).
pub fn read_to_string(path: &Path) -> std::io::Result<String> {
    let text = std::fs::read_to_string(path)?;
    note(path);
    Ok(text)
}

/// Read a file's bytes as an input (and remember it).
pub fn read(path: &Path) -> std::io::Result<Vec<u8>> {
    let bytes = std::fs::read(path)?;
    note(path);
    Ok(bytes)
}

/// Remember `path` as an input.
pub fn note(path: &Path) {
    if let Ok(c) = std::fs::canonicalize(path) {
        if let Ok(mut l) = LOG.lock() {
            l.push(c.clone());
        }
        if let Ok(mut v) = READ.lock() {
            if !v.contains(&c) {
                v.push(c);
            }
        }
    }
}

/// Whether `path` (resolved) is a file this process has read.
pub fn was_read(path: &Path) -> bool {
    match std::fs::canonicalize(path) {
        Ok(c) => READ.lock().map(|v| v.contains(&c)).unwrap_or(false),
        Err(_) => false,
    }
}

/// How many reads this process has made: a mark for [`reads_since`].
pub fn reads() -> usize {
    LOG.lock().map(|l| l.len()).unwrap_or(0)
}

/// The files read (resolved) since the mark `from` of [`reads`], in order, each once.
pub fn reads_since(from: usize) -> Vec<PathBuf> {
    let mut out: Vec<PathBuf> = Vec::new();
    if let Ok(l) = LOG.lock() {
        for p in l.iter().skip(from) {
            if !out.contains(p) {
                out.push(p.clone());
            }
        }
    }
    out
}
