//! TNO's `.tir` tyre property file (the format MF-Tyre, Adams and Chrono read): `[SECTION]`
//! headers, `KEY = value` lines (numbers, or strings in single quotes), comments from `$` or
//! `!` to the end of the line, and tables such as `[SHAPE]` whose rows are not keys (skipped).
//! Keys are matched without regard to case. Read here: the [UNITS] (SI only), the model
//! version (`FITTYP = 61`, Magic Formula 6.1), `TYRESIDE`, and the coefficients of
//! [`TIR_KEYS`]; every other key is ignored.

use std::collections::BTreeMap;
use std::path::Path;

use super::Mf61;
use crate::error::{Error, Location};

/// Every key Wishbone reads from a `.tir` file: its section, its name and its default
/// (`None`: the file must give it; a file without it is refused, naming the key).
pub const TIR_KEYS: &[(&str, &str, Option<f64>)] = &[
    ("MODEL", "VXLOW", Some(1.0)),
    ("DIMENSION", "UNLOADED_RADIUS", None),
    ("OPERATING_CONDITIONS", "INFLPRES", Some(f64::NAN)),
    ("OPERATING_CONDITIONS", "NOMPRES", Some(f64::NAN)),
    ("VERTICAL", "FNOMIN", None),
    ("SCALING_COEFFICIENTS", "LFZO", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LCX", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LMUX", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LEX", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LKX", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LHX", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LVX", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LXAL", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LCY", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LMUY", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LEY", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LKY", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LKYC", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LKZC", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LHY", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LVY", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LTR", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LRES", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LYKA", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LVYKA", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LS", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LSGKP", Some(1.0)),
    ("SCALING_COEFFICIENTS", "LSGAL", Some(1.0)),
    ("LONGITUDINAL_COEFFICIENTS", "PCX1", None),
    ("LONGITUDINAL_COEFFICIENTS", "PDX1", None),
    ("LONGITUDINAL_COEFFICIENTS", "PDX2", None),
    ("LONGITUDINAL_COEFFICIENTS", "PDX3", None),
    ("LONGITUDINAL_COEFFICIENTS", "PEX1", None),
    ("LONGITUDINAL_COEFFICIENTS", "PEX2", None),
    ("LONGITUDINAL_COEFFICIENTS", "PEX3", None),
    ("LONGITUDINAL_COEFFICIENTS", "PEX4", None),
    ("LONGITUDINAL_COEFFICIENTS", "PKX1", None),
    ("LONGITUDINAL_COEFFICIENTS", "PKX2", None),
    ("LONGITUDINAL_COEFFICIENTS", "PKX3", None),
    ("LONGITUDINAL_COEFFICIENTS", "PHX1", None),
    ("LONGITUDINAL_COEFFICIENTS", "PHX2", None),
    ("LONGITUDINAL_COEFFICIENTS", "PVX1", None),
    ("LONGITUDINAL_COEFFICIENTS", "PVX2", None),
    ("LONGITUDINAL_COEFFICIENTS", "RBX1", None),
    ("LONGITUDINAL_COEFFICIENTS", "RBX2", None),
    ("LONGITUDINAL_COEFFICIENTS", "RBX3", None),
    ("LONGITUDINAL_COEFFICIENTS", "RCX1", None),
    ("LONGITUDINAL_COEFFICIENTS", "REX1", None),
    ("LONGITUDINAL_COEFFICIENTS", "REX2", None),
    ("LONGITUDINAL_COEFFICIENTS", "RHX1", None),
    ("LONGITUDINAL_COEFFICIENTS", "PPX1", Some(0.0)),
    ("LONGITUDINAL_COEFFICIENTS", "PPX2", Some(0.0)),
    ("LONGITUDINAL_COEFFICIENTS", "PPX3", Some(0.0)),
    ("LONGITUDINAL_COEFFICIENTS", "PPX4", Some(0.0)),
    ("LONGITUDINAL_COEFFICIENTS", "PTX1", None),
    ("LONGITUDINAL_COEFFICIENTS", "PTX2", None),
    ("LONGITUDINAL_COEFFICIENTS", "PTX3", None),
    ("LATERAL_COEFFICIENTS", "PCY1", None),
    ("LATERAL_COEFFICIENTS", "PDY1", None),
    ("LATERAL_COEFFICIENTS", "PDY2", None),
    ("LATERAL_COEFFICIENTS", "PDY3", None),
    ("LATERAL_COEFFICIENTS", "PEY1", None),
    ("LATERAL_COEFFICIENTS", "PEY2", None),
    ("LATERAL_COEFFICIENTS", "PEY3", None),
    ("LATERAL_COEFFICIENTS", "PEY4", None),
    ("LATERAL_COEFFICIENTS", "PEY5", None),
    ("LATERAL_COEFFICIENTS", "PKY1", None),
    ("LATERAL_COEFFICIENTS", "PKY2", None),
    ("LATERAL_COEFFICIENTS", "PKY3", None),
    ("LATERAL_COEFFICIENTS", "PKY4", None),
    ("LATERAL_COEFFICIENTS", "PKY5", None),
    ("LATERAL_COEFFICIENTS", "PKY6", None),
    ("LATERAL_COEFFICIENTS", "PKY7", None),
    ("LATERAL_COEFFICIENTS", "PHY1", None),
    ("LATERAL_COEFFICIENTS", "PHY2", None),
    ("LATERAL_COEFFICIENTS", "PVY1", None),
    ("LATERAL_COEFFICIENTS", "PVY2", None),
    ("LATERAL_COEFFICIENTS", "PVY3", None),
    ("LATERAL_COEFFICIENTS", "PVY4", None),
    ("LATERAL_COEFFICIENTS", "RBY1", None),
    ("LATERAL_COEFFICIENTS", "RBY2", None),
    ("LATERAL_COEFFICIENTS", "RBY3", None),
    ("LATERAL_COEFFICIENTS", "RBY4", None),
    ("LATERAL_COEFFICIENTS", "RCY1", None),
    ("LATERAL_COEFFICIENTS", "REY1", None),
    ("LATERAL_COEFFICIENTS", "REY2", None),
    ("LATERAL_COEFFICIENTS", "RHY1", None),
    ("LATERAL_COEFFICIENTS", "RHY2", None),
    ("LATERAL_COEFFICIENTS", "RVY1", None),
    ("LATERAL_COEFFICIENTS", "RVY2", None),
    ("LATERAL_COEFFICIENTS", "RVY3", None),
    ("LATERAL_COEFFICIENTS", "RVY4", None),
    ("LATERAL_COEFFICIENTS", "RVY5", None),
    ("LATERAL_COEFFICIENTS", "RVY6", None),
    ("LATERAL_COEFFICIENTS", "PPY1", Some(0.0)),
    ("LATERAL_COEFFICIENTS", "PPY2", Some(0.0)),
    ("LATERAL_COEFFICIENTS", "PPY3", Some(0.0)),
    ("LATERAL_COEFFICIENTS", "PPY4", Some(0.0)),
    ("LATERAL_COEFFICIENTS", "PPY5", Some(0.0)),
    ("LATERAL_COEFFICIENTS", "PTY1", None),
    ("LATERAL_COEFFICIENTS", "PTY2", None),
    ("ALIGNING_COEFFICIENTS", "QBZ1", None),
    ("ALIGNING_COEFFICIENTS", "QBZ2", None),
    ("ALIGNING_COEFFICIENTS", "QBZ3", None),
    ("ALIGNING_COEFFICIENTS", "QBZ4", None),
    ("ALIGNING_COEFFICIENTS", "QBZ5", None),
    ("ALIGNING_COEFFICIENTS", "QBZ9", None),
    ("ALIGNING_COEFFICIENTS", "QBZ10", None),
    ("ALIGNING_COEFFICIENTS", "QCZ1", None),
    ("ALIGNING_COEFFICIENTS", "QDZ1", None),
    ("ALIGNING_COEFFICIENTS", "QDZ2", None),
    ("ALIGNING_COEFFICIENTS", "QDZ3", None),
    ("ALIGNING_COEFFICIENTS", "QDZ4", None),
    ("ALIGNING_COEFFICIENTS", "QDZ6", None),
    ("ALIGNING_COEFFICIENTS", "QDZ7", None),
    ("ALIGNING_COEFFICIENTS", "QDZ8", None),
    ("ALIGNING_COEFFICIENTS", "QDZ9", None),
    ("ALIGNING_COEFFICIENTS", "QDZ10", None),
    ("ALIGNING_COEFFICIENTS", "QDZ11", None),
    ("ALIGNING_COEFFICIENTS", "QEZ1", None),
    ("ALIGNING_COEFFICIENTS", "QEZ2", None),
    ("ALIGNING_COEFFICIENTS", "QEZ3", None),
    ("ALIGNING_COEFFICIENTS", "QEZ4", None),
    ("ALIGNING_COEFFICIENTS", "QEZ5", None),
    ("ALIGNING_COEFFICIENTS", "QHZ1", None),
    ("ALIGNING_COEFFICIENTS", "QHZ2", None),
    ("ALIGNING_COEFFICIENTS", "QHZ3", None),
    ("ALIGNING_COEFFICIENTS", "QHZ4", None),
    ("ALIGNING_COEFFICIENTS", "SSZ1", None),
    ("ALIGNING_COEFFICIENTS", "SSZ2", None),
    ("ALIGNING_COEFFICIENTS", "SSZ3", None),
    ("ALIGNING_COEFFICIENTS", "SSZ4", None),
    ("ALIGNING_COEFFICIENTS", "PPZ1", Some(0.0)),
    ("ALIGNING_COEFFICIENTS", "PPZ2", Some(0.0)),
];

/// The [UNITS] a file must name: the SI system the coefficients are read in.
const UNITS: [(&str, &[&str]); 5] = [
    ("LENGTH", &["meter", "metre", "m"]),
    ("FORCE", &["newton", "n"]),
    ("ANGLE", &["radian", "radians", "rad"]),
    ("MASS", &["kg", "kilogram"]),
    ("TIME", &["second", "s", "sec"]),
];

/// One `KEY = value` of the file: its section, value text and line.
struct Entry {
    section: String,
    value: String,
    line: usize,
}

/// Read a Magic Formula 6.1 `.tir` file. Refused, with the file, line and key: a file that is
/// not SI (its [UNITS]), not MF 6.1 (`FITTYP`), missing a key of [`TIR_KEYS`] without a
/// default, with a value that is not a finite number, or with a key written twice.
pub fn read_tir(path: &Path) -> Result<Mf61, Error> {
    let text = crate::inputs::read_to_string(path)
        .map_err(|e| Error::input(Location::file(path), format!("cannot read: {e}")))?;
    parse_tir(path, &text)
}

/// [`read_tir`] on a file's text already read (`path` names it in messages).
pub fn parse_tir(path: &Path, text: &str) -> Result<Mf61, Error> {
    let at = |line: usize, key: &str| {
        Location::file(path)
            .with_line(Some(line))
            .with_element(key.to_string())
    };
    let mut section = String::new();
    let mut entries: BTreeMap<String, Entry> = BTreeMap::new();
    for (i, raw) in text.lines().enumerate() {
        let line = i + 1;
        // Comments: `$` or `!` to the end of the line, outside a quoted string.
        let mut code = String::new();
        let mut quoted = false;
        for ch in raw.chars() {
            if ch == '\'' {
                quoted = !quoted;
            }
            if !quoted && (ch == '$' || ch == '!') {
                break;
            }
            code.push(ch);
        }
        let code = code.trim();
        if code.is_empty() {
            continue;
        }
        if let Some(rest) = code.strip_prefix('[') {
            let name = rest.strip_suffix(']').ok_or_else(|| {
                Error::input(
                    Location::file(path).with_line(Some(line)),
                    format!("'{code}' is not a section header ([NAME])"),
                )
            })?;
            section = name.trim().to_ascii_uppercase();
            continue;
        }
        let Some((k, v)) = code.split_once('=') else {
            // Rows of a table section ([SHAPE]: `{radial width}` and number pairs).
            continue;
        };
        let key = k.trim().to_ascii_uppercase();
        if key.is_empty() {
            return Err(Error::input(
                Location::file(path).with_line(Some(line)),
                "a value with no key before its '='",
            ));
        }
        if let Some(prev) = entries.get(&key) {
            return Err(Error::input(
                at(line, &key),
                format!("written twice (first on line {})", prev.line),
            ));
        }
        entries.insert(
            key,
            Entry {
                section: section.clone(),
                value: v.trim().to_string(),
                line,
            },
        );
    }
    let string = |key: &str| -> Option<(String, usize)> {
        entries.get(key).map(|e| {
            (
                e.value.trim_matches('\'').trim().to_ascii_lowercase(),
                e.line,
            )
        })
    };
    // [UNITS]: every coefficient is read in SI.
    for (key, allowed) in UNITS {
        match string(key) {
            None => {
                return Err(Error::input(
                    Location::file(path).with_element(format!("[UNITS] {key}")),
                    format!(
                        "missing: the file must name its unit system (SI: {key} = '{}')",
                        allowed[0]
                    ),
                ))
            }
            Some((v, line)) if !allowed.contains(&v.as_str()) => {
                return Err(Error::input(
                    at(line, &format!("[UNITS] {key}")),
                    format!(
                        "'{v}': only SI files are read ({key} = '{}'); convert the file",
                        allowed[0]
                    ),
                ))
            }
            Some(_) => {}
        }
    }
    if let Some((p, line)) = string("PRESSURE") {
        if !["pascal", "pa"].contains(&p.as_str()) {
            return Err(Error::input(
                at(line, "[UNITS] PRESSURE"),
                format!("'{p}': only SI files are read (PRESSURE = 'pascal')"),
            ));
        }
    }
    // The model: Magic Formula 6.1.
    match entries.get("FITTYP") {
        None => {
            return Err(Error::input(
                Location::file(path).with_element("[MODEL] FITTYP"),
                "missing: the Magic Formula version (FITTYP = 61 for MF 6.1, the one read)",
            ))
        }
        Some(e) if e.value.trim() != "61" => {
            return Err(Error::input(
                at(e.line, "[MODEL] FITTYP"),
                format!(
                    "{}: only Magic Formula 6.1 files (FITTYP = 61) are read",
                    e.value.trim()
                ),
            ))
        }
        Some(_) => {}
    }
    let measured_left = match string("TYRESIDE") {
        None => true,
        Some((s, _)) if s == "left" => true,
        Some((s, _)) if s == "right" => false,
        Some((s, line)) => {
            return Err(Error::input(
                at(line, "[MODEL] TYRESIDE"),
                format!("'{s}': 'LEFT' or 'RIGHT'"),
            ))
        }
    };
    let mut p = Mf61 {
        source: path.display().to_string(),
        measured_left,
        ..Mf61::default()
    };
    for (sec, key, default) in TIR_KEYS {
        let v = match entries.get(*key) {
            None => default.ok_or_else(|| {
                Error::input(
                    Location::file(path).with_element(format!("[{sec}] {key}")),
                    "missing: Magic Formula 6.1 needs it (the manual lists the keys read)",
                )
            })?,
            Some(e) => {
                let name = format!("[{}] {key}", e.section);
                let t = e.value.replace(['D', 'd'], "E");
                let v: f64 = t.parse().map_err(|_| {
                    Error::input(at(e.line, &name), format!("'{}' is not a number", e.value))
                })?;
                if !v.is_finite() {
                    return Err(Error::input(
                        at(e.line, &name),
                        format!("{} is not a finite number", e.value),
                    ));
                }
                v
            }
        };
        if let Some(slot) = p.slot(key) {
            *slot = v;
        }
    }
    // Inflation at its nominal value when the file gives neither.
    match (p.inflpres.is_nan(), p.nompres.is_nan()) {
        (true, true) => (p.inflpres, p.nompres) = (1.0, 1.0),
        (false, true) | (true, false) => {
            let missing = if p.nompres.is_nan() {
                "NOMPRES"
            } else {
                "INFLPRES"
            };
            return Err(Error::input(
                Location::file(path).with_element(format!("[OPERATING_CONDITIONS] {missing}")),
                "missing: INFLPRES and NOMPRES come together (or neither: nominal pressure)",
            ));
        }
        (false, false) => {}
    }
    for (key, v) in [
        ("[DIMENSION] UNLOADED_RADIUS", p.unloaded_radius),
        ("[VERTICAL] FNOMIN", p.fnomin),
        ("[OPERATING_CONDITIONS] NOMPRES", p.nompres),
        ("[SCALING_COEFFICIENTS] LFZO", p.lfzo),
        ("[LONGITUDINAL_COEFFICIENTS] PCX1", p.pcx1),
        ("[LATERAL_COEFFICIENTS] PCY1", p.pcy1),
    ] {
        if v <= 0.0 {
            let line = key
                .split_once(' ')
                .and_then(|(_, k)| entries.get(k))
                .map(|e| e.line);
            return Err(Error::input(
                Location::file(path).with_line(line).with_element(key),
                format!("{v} must be above zero"),
            ));
        }
    }
    Ok(p)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn comments_strings_and_tables_are_read_around() {
        let text = "[UNITS]\nLENGTH = 'meter' $ c\nFORCE='newton'\nANGLE = 'radians'\n\
                    MASS = 'kg'\nTIME = 'second'\n[MODEL]\nFITTYP = 61\n[SHAPE]\n{radial width}\n 1.0 0.0\n";
        let e = parse_tir(Path::new("x.tir"), text).unwrap_err().to_string();
        assert!(e.contains("UNLOADED_RADIUS"), "{e}");
    }
}
