//! The files this process has read as inputs (scenes, URDFs, car files, sweep parts), so that
//! no output is written over one. A leaf: readers note, writers ask.

use std::path::{Path, PathBuf};
use std::sync::Mutex;

static READ: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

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
