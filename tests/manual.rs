//! The manual (docs/, an mdBook) against the code it describes: its URDF reference is the
//! loader's own table, its scene reference lists every key the parser accepts (asked of the
//! parser, section by section) and no key it refuses, its links resolve, its tutorial's scene
//! runs, and `mdbook build` builds it.

mod common;
use common::*;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn docs() -> PathBuf {
    root().join("docs/src")
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The block between `<!-- generated: NAME -->` and `<!-- end: NAME -->`.
fn generated(text: &str, name: &str) -> (usize, usize) {
    let open = format!("<!-- generated: {name} -->\n");
    let close = format!("<!-- end: {name} -->");
    let a = text.find(&open).expect("the generated block's start") + open.len();
    let b = text.find(&close).expect("the generated block's end");
    (a, b)
}

#[test]
fn the_urdf_reference_is_the_loader_s_table() {
    let mut want = String::from("| element | attributes it accepts |\n|---|---|\n");
    for (el, attrs) in wishbone::model::urdf::EXTENSION {
        let a: Vec<String> = attrs.iter().map(|a| format!("`{a}`")).collect();
        want.push_str(&format!("| `wb:{el}` | {} |\n", a.join(", ")));
    }
    let path = docs().join("reference/urdf.md");
    let text = read(&path);
    let (a, b) = generated(&text, "wb-elements");
    if std::env::var_os("WISHBONE_BLESS").is_some() {
        let new = format!("{}{want}{}", &text[..a], &text[b..]);
        std::fs::write(&path, new).unwrap();
        return;
    }
    assert_eq!(
        &text[a..b],
        want,
        "docs/src/reference/urdf.md is not the loader's table: WISHBONE_BLESS=1 cargo test --release --test manual rewrites it"
    );
    // The descriptive table above names every element too.
    for (el, _) in wishbone::model::urdf::EXTENSION {
        assert!(
            text[..a].contains(&format!("<wb:{el}")),
            "reference/urdf.md does not describe wb:{el}"
        );
    }
}

/// The keys in backticks in the first column of each table of a section (`## …` to the next).
fn documented(page: &str, heading: &str) -> BTreeSet<String> {
    let at = page
        .find(&format!("\n## {heading}\n"))
        .unwrap_or_else(|| panic!("reference/scene.md has no section '## {heading}'"));
    let rest = &page[at + 4 + heading.len()..];
    let end = rest.find("\n## ").unwrap_or(rest.len());
    let mut keys = BTreeSet::new();
    for line in rest[..end].lines() {
        let Some(cell) = line.strip_prefix("| ") else {
            continue;
        };
        let first = cell.split(" |").next().unwrap();
        for part in first.split('`').skip(1).step_by(2) {
            keys.insert(part.to_string());
        }
    }
    keys.remove("key");
    keys
}

/// The keys a parser error lists after "expected one of" (backticked or not).
fn listed(msg: &str) -> BTreeSet<String> {
    // serde: "expected one of `a`, `b`", "expected `a` or `b`", "expected `a`".
    let (at, len) = match msg.find("expected one of ") {
        Some(i) => (i, "expected one of ".len()),
        None => (
            msg.find("expected ")
                .unwrap_or_else(|| panic!("no key list in: {msg}")),
            "expected ".len(),
        ),
    };
    let list = &msg[at + len..];
    let list = list.split(" (").next().unwrap();
    list.split(", ")
        .flat_map(|k| k.split(" or "))
        .map(|k| k.trim().trim_matches('`').to_string())
        .collect()
}

/// Ask the parser which keys a section accepts: load `scene` with an unknown key there.
fn accepted_by_set(scene: &str, section: &str) -> BTreeSet<String> {
    let set = if section.is_empty() {
        "zzz_probe=1".to_string()
    } else {
        format!("{section}.zzz_probe=1")
    };
    let e = wishbone::scene::Scene::load(&root().join("scenes").join(scene), &[set])
        .err()
        .unwrap_or_else(|| panic!("{scene}: an unknown key in [{section}] was accepted"));
    listed(&e.to_string())
}

/// The same for a section `--set` cannot reach (an array of tables, an inline table): the
/// default scene with `extra` appended.
fn accepted_with(extra: &str) -> BTreeSet<String> {
    let dir = tempfile::tempdir().unwrap();
    let text = read(&root().join("scenes/default.toml")).replace(
        "\"../urdf/",
        &format!("\"{}/", root().join("urdf").display()),
    );
    let p = dir.path().join("probe.toml");
    std::fs::write(&p, format!("{text}\n{extra}\n")).unwrap();
    let e = wishbone::scene::Scene::load(&p, &[])
        .err()
        .unwrap_or_else(|| panic!("an unknown key was accepted in: {extra}"));
    listed(&e.to_string())
}

#[test]
fn the_scene_reference_lists_every_key_the_parser_accepts() {
    let page = read(&docs().join("reference/scene.md"));
    let mut gaps = Vec::new();
    let mut check = |heading: &str, mut keys: BTreeSet<String>, extra: &[&str]| {
        for e in extra {
            keys.insert(e.to_string());
        }
        let doc = documented(&page, heading);
        for k in keys.difference(&doc) {
            gaps.push(format!(
                "[{heading}] accepts `{k}`, which the reference does not list"
            ));
        }
        for k in doc.difference(&keys) {
            gaps.push(format!(
                "[{heading}] lists `{k}`, which the parser does not accept"
            ));
        }
    };
    check("Top level", accepted_by_set("default.toml", ""), &[]);
    // A lumped model's keys and its `type` and `preset`.
    check(
        "[model] type = \"quarter_car\"",
        accepted_by_set("seed001_quarter_step.toml", "model"),
        &["type", "preset"],
    );
    let half = accepted_by_set("seed003_halfcar_weights.toml", "model");
    assert_eq!(half, accepted_by_set("seed003_halfcar_4dof.toml", "model"));
    check("[model] type = \"half_car\" / \"half_car_4dof\"", half, &[]);
    check(
        "[model] type = \"full_car\"",
        accepted_by_set("seed000_fullcar.toml", "model"),
        &[],
    );
    check(
        "[model] type = \"multibody\"",
        accepted_by_set("default.toml", "model"),
        &[],
    );
    check(
        "[model] type = \"linearised\"",
        accepted_by_set("seed002_linearised.toml", "model"),
        &[],
    );
    check(
        "[model] type = \"car\"",
        accepted_by_set("car_bump_one_side.toml", "model"),
        &[],
    );
    check("[sim]", accepted_by_set("default.toml", "sim"), &[]);
    let road = accepted_by_set("default.toml", "road");
    for (scene, sec) in [
        ("real_corner_steer.toml", "steering"),
        ("car_lateral_ramp.toml", "lateral"),
        ("car_braking_pulse.toml", "longitudinal"),
    ] {
        assert_eq!(
            accepted_by_set(scene, sec),
            road,
            "[{sec}] takes the road's keys"
        );
    }
    check("[road]", road, &[]);
    check("[output]", accepted_by_set("default.toml", "output"), &[]);
    check(
        "[[case]]",
        accepted_with("[[case]]\nname = \"probe\"\nzzz_probe = 1"),
        &[],
    );
    check(
        "[[expect]]",
        accepted_with("[[expect]]\nmetric = \"rms_body_az_mps2\"\nzzz_probe = 1"),
        &[],
    );
    // Every controller's fields, and its `type`.
    let mut controller = BTreeSet::new();
    for c in [
        "type = \"pid\", kp = 1.0, ki = 0.0, kd = 0.0",
        "type = \"pi\", kp = 1.0, ki = 0.0",
        "type = \"skyhook\", c_sky_ns_per_m = 1.0",
        "type = \"seed002_pid\"",
    ] {
        controller.extend(accepted_with(&format!(
            "[[case]]\nname = \"probe\"\ncontroller = {{ {c}, zzz_probe = 1 }}"
        )));
    }
    controller.insert("type".into());
    check("controller", controller, &[]);
    check(
        "[sweep]",
        wishbone::scene::SWEEP_KEYS
            .iter()
            .map(|s| s.to_string())
            .collect(),
        &[],
    );
    check(
        "[optimize]",
        accepted_by_set("seed000_optimize.toml", "optimize"),
        &[],
    );
    assert!(
        gaps.is_empty(),
        "reference/scene.md:\n  {}",
        gaps.join("\n  ")
    );
}

/// Every relative link and image in the manual and the README points at a file that exists,
/// and every chapter is in the book's summary.
#[test]
fn the_manual_s_links_resolve() {
    let mut pages = vec![root().join("README.md")];
    fn walk(d: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().map(|x| x == "md").unwrap_or(false) {
                out.push(p);
            }
        }
    }
    walk(&docs(), &mut pages);
    let summary = read(&docs().join("SUMMARY.md"));
    let mut broken = Vec::new();
    for page in &pages {
        let text = read(page);
        let mut rest = text.as_str();
        while let Some(i) = rest.find("](") {
            rest = &rest[i + 2..];
            let Some(j) = rest.find(')') else { break };
            let target = &rest[..j];
            rest = &rest[j..];
            if target.is_empty() || target.contains("://") || target.starts_with('#') {
                continue;
            }
            let file = target.split('#').next().unwrap();
            let p = page.parent().unwrap().join(file);
            if !p.exists() {
                broken.push(format!(
                    "{}: {target}",
                    page.strip_prefix(root()).unwrap().display()
                ));
            }
        }
        if page.starts_with(docs()) && !page.ends_with("SUMMARY.md") {
            let rel = page
                .strip_prefix(docs())
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            assert!(
                summary.contains(&format!("({rel})")),
                "{rel} is not in SUMMARY.md"
            );
        }
    }
    assert!(
        broken.is_empty(),
        "broken links:\n  {}",
        broken.join("\n  ")
    );
    assert!(
        read(&root().join("README.md")).lines().count() <= 250,
        "the README stays short: the manual holds the rest"
    );
}

/// The tutorial's scene, on the shipped corner, loads and runs through `wishbone check`.
#[test]
fn the_tutorial_s_scene_runs() {
    let text = read(&docs().join("your-corner.md"));
    let at = text.find("```toml\n").expect("a scene in the tutorial") + 8;
    let scene = &text[at..at + text[at..].find("```").unwrap()];
    let urdf = root().join("urdf/quarter_car_double_wishbone.urdf");
    let scene = scene.replace("\"my_corner.urdf\"", &format!("\"{}\"", urdf.display()));
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("my_scene.toml");
    std::fs::write(&p, scene).unwrap();
    let sc = wishbone::scene::Scene::load(&p, &[]).expect("the tutorial's scene loads");
    assert_eq!(sc.cases.len(), 1);
    let o = std::process::Command::new(env!("CARGO_BIN_EXE_wishbone"))
        .args([
            "simulate",
            p.to_str().unwrap(),
            "--set",
            "sim.duration_s=0.2",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// `mdbook build` builds the manual (mdBook is installed by scripts/test; under CI a missing
/// mdbook fails this test).
#[test]
fn the_manual_builds() {
    let Some(mdbook) = mdbook() else {
        return;
    };
    let out = tempfile::tempdir().unwrap();
    let o = std::process::Command::new(mdbook)
        .args(["build", "docs", "--dest-dir"])
        .arg(out.path())
        .current_dir(root())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "mdbook build: {err}");
    assert!(!err.contains("WARN"), "mdbook build warns: {err}");
    assert!(out.path().join("reference/scene.html").exists());
    assert!(out.path().join("your-corner.html").exists());
}

/// The study reference lists exactly the keys the study parser accepts, section by section
/// (asked of it with an unknown key in each).
#[test]
fn the_study_reference_lists_every_key_the_parser_accepts() {
    let page = read(&docs().join("reference/design.md"));
    let dir = tempfile::tempdir().unwrap();
    let base = format!(
        "urdf = \"{}\"\ntravel_mm = [-50, 50]\n",
        root()
            .join("urdf/quarter_car_double_wishbone.urdf")
            .display()
    );
    let free = "[[free]]\ncoords = [\"TIEROD_C.z\"]\nbounds_mm = [-10, 10]\n";
    let target = "[[target]]\ncurve = \"toe_deg\"\nvalue = 0\n";
    let probe = "zzz_probe = 1\n";
    let box_ = "[[limits.box]]\npoint = \"UCA_F\"\nmin_mm = [0, 0, 0]\nmax_mm = [1, 1, 1]\n";
    let cases = [
        ("Top level", format!("{base}{probe}{free}{target}")),
        ("[[free]]", format!("{base}{free}{probe}{target}")),
        ("[[target]]", format!("{base}{free}{target}{probe}")),
        ("[limits]", format!("{base}{free}{target}[limits]\n{probe}")),
        (
            "[[limits.box]]",
            format!("{base}{free}{target}[limits]\n{box_}{probe}"),
        ),
    ];
    let mut gaps = Vec::new();
    for (heading, text) in cases {
        let p = dir.path().join("probe.toml");
        std::fs::write(&p, text).unwrap();
        let e = wishbone::experiment::design::Study::load(&p)
            .err()
            .unwrap_or_else(|| panic!("{heading}: an unknown key was accepted"))
            .to_string();
        assert!(e.contains("zzz_probe"), "{heading}: {e}");
        let accepted = listed(&e);
        let doc = documented(&page, heading);
        if accepted != doc {
            gaps.push(format!("{heading}: parser {accepted:?}, page {doc:?}"));
        }
    }
    assert!(
        gaps.is_empty(),
        "reference/design.md:\n  {}",
        gaps.join("\n  ")
    );
}

/// The handling chapter's list of the `.tir` keys read is the loader's own table
/// (`model::tire::TIR_KEYS`): each section's keys, grouped by the default a file may leave
/// them at.
#[test]
fn the_handling_chapter_lists_the_tir_keys_the_loader_reads() {
    /// A section's keys, grouped by their default.
    type Groups<'a> = Vec<(String, Vec<&'a str>)>;
    let mut sections: Vec<(&str, Groups)> = Vec::new();
    for (sec, key, default) in wishbone::model::tire::TIR_KEYS {
        let group = match default {
            None => "required".to_string(),
            Some(v) if v.is_nan() => "both or neither (without: no pressure terms)".to_string(),
            Some(v) => format!("default {v}"),
        };
        if sections.last().map(|s| s.0) != Some(*sec) {
            sections.push((sec, Vec::new()));
        }
        let groups = &mut sections.last_mut().unwrap().1;
        match groups.iter_mut().find(|g| g.0 == group) {
            Some(g) => g.1.push(key),
            None => groups.push((group, vec![key])),
        }
    }
    let mut want = String::from("| section | keys read |\n|---|---|\n");
    for (sec, groups) in &sections {
        let cells: Vec<String> = groups
            .iter()
            .map(|(g, keys)| {
                let k: Vec<String> = keys.iter().map(|k| format!("`{k}`")).collect();
                format!("{g}: {}", k.join(", "))
            })
            .collect();
        want.push_str(&format!("| `[{sec}]` | {} |\n", cells.join("; ")));
    }
    let path = docs().join("handling.md");
    let text = read(&path);
    let (a, b) = generated(&text, "tir-keys");
    if std::env::var_os("WISHBONE_BLESS").is_some() {
        let new = format!("{}{want}{}", &text[..a], &text[b..]);
        std::fs::write(&path, new).unwrap();
        return;
    }
    assert_eq!(
        &text[a..b],
        want,
        "docs/src/handling.md is not the loader's .tir table: WISHBONE_BLESS=1 cargo test --release --test manual rewrites it"
    );
}
