//! The house's one rule: data flows one way, model → kinematics → reduce → plant → experiment →
//! output → cli, with small leaf modules (error, inputs, road, control, record, ga) that every
//! layer may use. This test reads every source file, resolves each `crate::…` / `super::…` /
//! `wishbone::…` path to the file it names, and fails on an import that points up a layer, on
//! a cycle between top-level modules, and on two files of one folder that import each other.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Each top-level module's layer; a module may use its own layer and those below.
const LAYERS: &[(&str, usize)] = &[
    ("error", 0),
    ("inputs", 0),
    ("road", 0),
    ("control", 0),
    ("record", 0),
    ("ga", 0),
    ("model", 1),
    ("kinematics", 2),
    ("reduce", 3),
    ("plant", 4),
    ("scene", 5),
    ("metrics", 5),
    ("experiment", 5),
    ("output", 6),
    ("cli", 7),
];

fn src() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

/// A file's module path: `src/plant/car.rs` → [plant, car]; `src/main.rs` and `src/cli/…` are
/// the cli layer.
fn module_of(file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src()).unwrap();
    let mut segs: Vec<String> = rel
        .iter()
        .map(|s| s.to_string_lossy().trim_end_matches(".rs").to_string())
        .collect();
    if segs.last().map(|s| s == "mod").unwrap_or(false) {
        segs.pop();
    }
    match segs.as_slice() {
        [one] if one == "lib" => vec![],
        [one] if one == "main" => vec!["cli".into()],
        _ => segs,
    }
}

/// The file that holds module `path` (the longest prefix that is a file or a folder).
fn file_of(path: &[String]) -> Option<PathBuf> {
    let mut dir = src();
    let mut found = None;
    for seg in path {
        let f = dir.join(format!("{seg}.rs"));
        let m = dir.join(seg).join("mod.rs");
        if f.exists() {
            found = Some(f);
        } else if m.exists() {
            found = Some(m);
        } else {
            break;
        }
        dir = dir.join(seg);
    }
    found
}

fn files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            files(&p, out);
        } else if p.extension().map(|x| x == "rs").unwrap_or(false) {
            out.push(p);
        }
    }
}

/// Code without comments, string literals or the unit-test module at its end.
fn code(text: &str) -> String {
    let text = match text.find("#[cfg(test)]\nmod tests") {
        Some(i) => &text[..i],
        None => text,
    };
    let mut out = String::new();
    for line in text.lines() {
        let mut in_str = false;
        let mut prev = ' ';
        let mut kept = String::new();
        let chars: Vec<char> = line.chars().collect();
        let mut i = 0;
        while i < chars.len() {
            let c = chars[i];
            if !in_str && c == '/' && chars.get(i + 1) == Some(&'/') {
                break;
            }
            if c == '"' && prev != '\\' && !(prev == '\'' && chars.get(i + 1) == Some(&'\'')) {
                in_str = !in_str;
            } else if !in_str {
                kept.push(c);
            }
            prev = c;
            i += 1;
        }
        out.push_str(&kept);
        out.push('\n');
    }
    out
}

fn ident_at(s: &[char], mut i: usize) -> (String, usize) {
    let start = i;
    while i < s.len() && (s[i].is_alphanumeric() || s[i] == '_') {
        i += 1;
    }
    (s[start..i].iter().collect(), i)
}

/// The paths of a use tree starting at `s[i]` (after a `::`): `a::b`, `{a, b::c}`, `self`.
fn tree(s: &[char], i: usize, prefix: &[String], out: &mut Vec<Vec<String>>) -> usize {
    let mut i = i;
    while i < s.len() && s[i].is_whitespace() {
        i += 1;
    }
    if i < s.len() && s[i] == '{' {
        i += 1;
        loop {
            i = tree(s, i, prefix, out);
            while i < s.len() && (s[i].is_whitespace() || s[i] == ',') {
                i += 1;
            }
            if i >= s.len() || s[i] == '}' {
                return i + 1;
            }
        }
    }
    let (id, j) = ident_at(s, i);
    if id.is_empty() {
        out.push(prefix.to_vec());
        return j.max(i + 1);
    }
    let mut p = prefix.to_vec();
    if id != "self" {
        p.push(id);
    }
    if s.get(j) == Some(&':') && s.get(j + 1) == Some(&':') {
        return tree(s, j + 2, &p, out);
    }
    out.push(p);
    j
}

/// Every module path a file's code names, resolved against the crate root.
fn imports(file: &Path) -> Vec<Vec<String>> {
    let text = code(&std::fs::read_to_string(file).unwrap());
    let s: Vec<char> = text.chars().collect();
    let me = module_of(file);
    let mut out = Vec::new();
    let mut i = 0;
    while i < s.len() {
        let boundary =
            i == 0 || !(s[i - 1].is_alphanumeric() || s[i - 1] == '_' || s[i - 1] == ':');
        let (id, j) = ident_at(&s, i);
        if id.is_empty() {
            i += 1;
            continue;
        }
        if boundary && s.get(j) == Some(&':') && s.get(j + 1) == Some(&':') {
            let base: Option<Vec<String>> = match id.as_str() {
                "crate" | "wishbone" => Some(vec![]),
                "super" => {
                    let mut b = me.clone();
                    let mut k = j + 2;
                    // super::super::…
                    loop {
                        let (nid, nj) = ident_at(&s, k);
                        if nid == "super" && s.get(nj) == Some(&':') {
                            b.pop();
                            k = nj + 2;
                        } else {
                            break;
                        }
                    }
                    b.pop(); // the first `super`
                    let mut got = Vec::new();
                    tree(&s, k, &b, &mut got);
                    out.extend(got);
                    i = k;
                    continue;
                }
                _ => None,
            };
            if let Some(b) = base {
                let mut got = Vec::new();
                i = tree(&s, j + 2, &b, &mut got);
                out.extend(got);
                continue;
            }
        }
        i = j;
    }
    out
}

fn layer(top: &str) -> usize {
    LAYERS
        .iter()
        .find(|(m, _)| *m == top)
        .map(|(_, l)| *l)
        .unwrap_or_else(|| panic!("module `{top}` has no layer in tests/layers.rs: give it one"))
}

struct Graph {
    /// file → files it imports (within the crate, never its own ancestors).
    edges: BTreeMap<PathBuf, BTreeSet<PathBuf>>,
    ups: Vec<String>,
    tops: BTreeMap<String, BTreeSet<String>>,
}

fn graph() -> Graph {
    let mut all = Vec::new();
    files(&src(), &mut all);
    all.sort();
    let mut g = Graph {
        edges: BTreeMap::new(),
        ups: Vec::new(),
        tops: BTreeMap::new(),
    };
    for f in &all {
        let me = module_of(f);
        let Some(my_top) = me.first().cloned() else {
            continue; // lib.rs declares the modules
        };
        let my_layer = layer(&my_top);
        for p in imports(f) {
            let Some(top) = p.first() else { continue };
            if top == "std"
                || top
                    .chars()
                    .next()
                    .map(|c| c.is_uppercase())
                    .unwrap_or(false)
            {
                continue; // crate-root re-exports (`crate::Error`)
            }
            if LAYERS.iter().all(|(m, _)| m != top) {
                continue;
            }
            if layer(top) > my_layer {
                g.ups.push(format!(
                    "{} (layer {my_layer}, {my_top}) imports {} (layer {}, {top})",
                    f.strip_prefix(src()).unwrap().display(),
                    p.join("::"),
                    layer(top)
                ));
            }
            if *top != my_top {
                g.tops
                    .entry(my_top.clone())
                    .or_default()
                    .insert(top.clone());
            }
            if let Some(target) = file_of(&p) {
                let ancestor = me.starts_with(&module_of(&target));
                if target != *f && !ancestor {
                    g.edges.entry(f.clone()).or_default().insert(target);
                }
            }
        }
    }
    g
}

#[test]
fn no_module_imports_from_a_layer_above_it() {
    let g = graph();
    assert!(
        g.ups.is_empty(),
        "imports that point up the layers:\n  {}",
        g.ups.join("\n  ")
    );
}

#[test]
fn top_level_modules_import_each_other_one_way() {
    let g = graph();
    let mut bad = Vec::new();
    for (a, outs) in &g.tops {
        for b in outs {
            if a < b && g.tops.get(b).map(|o| o.contains(a)).unwrap_or(false) {
                bad.push(format!("{a} ↔ {b}"));
            }
        }
    }
    assert!(bad.is_empty(), "modules that import each other: {bad:?}");
}

#[test]
fn no_two_files_import_each_other() {
    let g = graph();
    let mut bad = Vec::new();
    for (a, outs) in &g.edges {
        for b in outs {
            if a < b && g.edges.get(b).map(|o| o.contains(a)).unwrap_or(false) {
                bad.push(format!(
                    "{} ↔ {}",
                    a.strip_prefix(src()).unwrap().display(),
                    b.strip_prefix(src()).unwrap().display()
                ));
            }
        }
    }
    assert!(
        bad.is_empty(),
        "files that import each other:\n  {}",
        bad.join("\n  ")
    );
}

/// The checker itself: it must see a path inside braces, through `super`, and an upward one.
#[test]
fn the_checker_reads_use_trees() {
    let s: Vec<char> = "{plant::{car, Mode}, self, road}".chars().collect();
    let mut out = Vec::new();
    tree(&s, 0, &["crate".to_string()], &mut out);
    let names: Vec<String> = out.iter().map(|p| p.join("::")).collect();
    assert_eq!(
        names,
        [
            "crate::plant::car",
            "crate::plant::Mode",
            "crate",
            "crate::road"
        ]
    );
    let f = src().join("plant/car.rs");
    let im = imports(&f);
    assert!(im
        .iter()
        .any(|p| p.first().map(|s| s == "model").unwrap_or(false)));
    // `super::` in src/output/shard.rs is `output`.
    let im = imports(&src().join("output/shard.rs"));
    assert!(
        im.iter().any(|p| p.join("::") == "output::sweep::write_to"),
        "{im:?}"
    );
    assert!(code("let a = \"crate::cli\"; // crate::cli\n").trim() == "let a = ;");
}
