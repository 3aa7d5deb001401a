//! Sharded sweeps for batch systems (Slurm job arrays, indexed jobs): a shard's part is its
//! rows as a sweep CSV plus a manifest beside it; merging checks that the parts belong to one
//! scene and one run, that every point is there exactly once, and gives back the rows of the
//! unsharded run, in its order.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};

use crate::error::{Error, Result};
use crate::experiment::sweep::{points, Row, Shard};
use crate::scene::{ModelSpec, Scene, SweepSpec};

/// What a part says of itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// The wishbone version that ran it.
    pub version: String,
    /// The scene file as given, and the `--set` overrides.
    pub scene: PathBuf,
    pub sets: Vec<String>,
    /// SHA-256 over the scene file, the overrides and every URDF and profile it reads.
    pub scene_hash: String,
    pub shard: Shard,
    /// Points of the whole grid, and those this part ran.
    pub total_points: usize,
    pub points: Vec<usize>,
    /// Rows in the part's CSV (points × cases × models).
    pub rows: usize,
    /// SHA-256 of the part's CSV as written (hex).
    pub rows_sha256: String,
}

fn hex(d: impl AsRef<[u8]>) -> String {
    d.as_ref().iter().map(|b| format!("{b:02x}")).collect()
}

/// The manifest beside a part's CSV.
pub fn manifest_path(csv: &Path) -> PathBuf {
    let mut s = csv.as_os_str().to_owned();
    s.push(".manifest.json");
    PathBuf::from(s)
}

/// The fingerprint of a scene with its overrides and the files it reads.
pub fn scene_hash(scene: &Scene, sets: &[String]) -> Result<String> {
    let mut h = Sha256::new();
    let read = |p: &Path| {
        crate::inputs::read(p)
            .map_err(|e| Error::usage(format!("{}: cannot read: {e}", p.display())))
    };
    h.update(read(&scene.path)?);
    for s in sets {
        h.update(b"\n--set ");
        h.update(s.as_bytes());
    }
    let mut files: Vec<&Path> = Vec::new();
    for c in &scene.cases {
        if let ModelSpec::Multibody(m) = &c.model {
            if !files.contains(&m.urdf_path.as_path()) {
                files.push(&m.urdf_path);
            }
        }
    }
    for f in files {
        h.update(b"\n");
        h.update(read(f)?);
    }
    Ok(hex(h.finalize()))
}

/// Write a shard's rows to `csv` and its manifest beside it (each atomically).
pub fn write_part(
    csv: &Path,
    scene: &Scene,
    sets: &[String],
    spec: &SweepSpec,
    shard: Shard,
    rows: &[Row],
) -> Result<Manifest> {
    let total = points(spec).len();
    let mut bytes = Vec::new();
    super::sweep::write_to(&mut bytes, spec, rows).map_err(|e| Error::output(csv, e))?;
    let m = Manifest {
        version: env!("CARGO_PKG_VERSION").into(),
        scene: scene.path.clone(),
        sets: sets.to_vec(),
        scene_hash: scene_hash(scene, sets)?,
        shard,
        total_points: total,
        points: shard.points(total),
        rows: rows.len(),
        rows_sha256: hex(Sha256::digest(&bytes)),
    };
    super::write_atomic(csv, |w| w.write_all(&bytes))?;
    let path = manifest_path(csv);
    let text = serde_json::to_string_pretty(&m).map_err(|e| Error::usage(e.to_string()))?;
    super::write_atomic(&path, |w| writeln!(w, "{text}"))?;
    Ok(m)
}

/// The merged parts: the scene (loaded as the parts ran it), its sweep and every row in the
/// unsharded run's order.
pub struct Merged {
    pub scene: Scene,
    pub sets: Vec<String>,
    pub spec: SweepSpec,
    pub rows: Vec<Row>,
}

/// A point list for messages: `1, 4, 7` (shortened past a dozen).
fn list(points: &[usize]) -> String {
    let mut s: Vec<String> = points.iter().take(12).map(|p| p.to_string()).collect();
    if points.len() > 12 {
        s.push(format!("… ({} in all)", points.len()));
    }
    s.join(", ")
}

/// Merge parts (their CSV paths). Refuses parts of different scenes, runs or versions, a
/// shard given twice or missing, a part whose rows are not its points', and a scene changed
/// since the parts ran.
pub fn merge(parts: &[PathBuf]) -> Result<Merged> {
    if parts.is_empty() {
        return Err(Error::usage("merge: name the parts' CSV files"));
    }
    let mut manifests = Vec::new();
    for p in parts {
        let mp = manifest_path(p);
        let text = crate::inputs::read_to_string(&mp).map_err(|e| {
            Error::usage(format!(
                "{}: cannot read the part's manifest {}: {e}",
                p.display(),
                mp.display()
            ))
        })?;
        let m: Manifest = serde_json::from_str(&text)
            .map_err(|e| Error::usage(format!("{}: corrupt manifest: {e}", mp.display())))?;
        if m.shard.count == 0 || m.shard.index >= m.shard.count {
            return Err(Error::usage(format!(
                "{}: corrupt manifest: shard {}/{} (the index must be below the count, the count at least 1)",
                mp.display(),
                m.shard.index,
                m.shard.count
            )));
        }
        manifests.push(m);
    }
    let first = &manifests[0];
    for (p, m) in parts.iter().zip(&manifests) {
        let what = if m.version != first.version {
            Some(format!("wishbone {} (not {})", m.version, first.version))
        } else if m.scene_hash != first.scene_hash || m.sets != first.sets {
            Some("another scene or other --set values".to_string())
        } else if m.shard.count != first.shard.count || m.total_points != first.total_points {
            Some(format!(
                "{} shards of {} points (not {} of {})",
                m.shard.count, m.total_points, first.shard.count, first.total_points
            ))
        } else if m.points != m.shard.points(m.total_points) {
            Some("points that are not its shard's".to_string())
        } else {
            None
        };
        if let Some(w) = what {
            return Err(Error::usage(format!(
                "{}: shard {}/{} belongs to {w} than {}",
                p.display(),
                m.shard.index,
                m.shard.count,
                parts[0].display()
            )));
        }
    }
    // The scene as the parts ran it, unchanged since; its grid bounds what a manifest may say.
    let scene = Scene::load(&first.scene, &first.sets)?;
    if scene_hash(&scene, &first.sets)? != first.scene_hash {
        return Err(Error::usage(format!(
            "{}: the scene (or a file it reads) changed since the parts ran",
            first.scene.display()
        )));
    }
    let spec = scene.sweep.clone().ok_or_else(|| {
        Error::usage(format!(
            "{}: the scene has no [sweep] table",
            first.scene.display()
        ))
    })?;
    let grid = points(&spec).len();
    if first.total_points != grid {
        return Err(Error::usage(format!(
            "{}: corrupt manifest: {} shards of {} points, but the scene's grid has {grid} points",
            manifest_path(&parts[0]).display(),
            first.shard.count,
            first.total_points
        )));
    }
    let n = first.shard.count;
    // More shards than parts: one is missing (found without a table of `n` entries).
    if n > parts.len() {
        let i = (0..=parts.len())
            .find(|i| !manifests.iter().any(|m| m.shard.index == *i))
            .unwrap_or(0);
        let s = Shard { index: i, count: n };
        let others = n - parts.len() - 1;
        return Err(Error::usage(format!(
            "shard {i}/{n} is missing (points {}){}; run it with --shard {i}/{n}",
            list(&s.points(first.total_points)),
            if others > 0 {
                format!(", and {others} other shard(s)")
            } else {
                String::new()
            }
        )));
    }
    let mut seen: Vec<Option<usize>> = vec![None; n];
    for (k, m) in manifests.iter().enumerate() {
        if let Some(j) = seen[m.shard.index] {
            return Err(Error::usage(format!(
                "shard {}/{n} is given twice: {} and {} (points {})",
                m.shard.index,
                parts[j].display(),
                parts[k].display(),
                list(&m.points)
            )));
        }
        seen[m.shard.index] = Some(k);
    }
    let missing: Vec<usize> = (0..n).filter(|i| seen[*i].is_none()).collect();
    if let Some(&i) = missing.first() {
        let s = Shard { index: i, count: n };
        return Err(Error::usage(format!(
            "shard {i}/{n} is missing (points {}){}; run it with --shard {i}/{n}",
            list(&s.points(first.total_points)),
            if missing.len() > 1 {
                format!(", and {} other shard(s)", missing.len() - 1)
            } else {
                String::new()
            }
        )));
    }
    let mut rows = Vec::new();
    for (p, m) in parts.iter().zip(&manifests) {
        // Read once: the rows parsed from the bytes their digest is taken over.
        let bytes = crate::inputs::read(p)
            .map_err(|e| Error::usage(format!("{}: cannot read: {e}", p.display())))?;
        let text = String::from_utf8(bytes)
            .map_err(|_| Error::usage(format!("{}: not a UTF-8 text file", p.display())))?;
        let r = super::sweep::parse(p, &text, &spec)?;
        let ok = r.len() == m.rows
            && r.iter().all(|row| m.shard.holds(row.point))
            && m.points.iter().all(|q| r.iter().any(|row| row.point == *q));
        if !ok {
            return Err(Error::usage(format!(
                "{}: shard {}/{n} is corrupt: {} rows where its manifest says {} for points {}",
                p.display(),
                m.shard.index,
                r.len(),
                m.rows,
                list(&m.points)
            )));
        }
        if hex(Sha256::digest(text.as_bytes())) != m.rows_sha256 {
            return Err(Error::usage(format!(
                "{}: shard {}/{n} is corrupt: its rows changed since it ran (their SHA-256 is not its manifest's)",
                p.display(),
                m.shard.index
            )));
        }
        rows.extend(r);
    }
    // The unsharded order: by point, and within a point as the parts wrote it.
    rows.sort_by_key(|r| r.point);
    Ok(Merged {
        scene,
        sets: first.sets.clone(),
        spec,
        rows,
    })
}
