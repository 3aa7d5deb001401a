//! The manual's quick tour (the README's ten lines are a part of it) and every example of `wishbone --help` and its commands' help run
//! as written, in order, from a scratch folder holding copies of `scenes/`, `urdf/`, `cars/`,
//! `studies/` and `tires/`: each exits 0 (the one that opens a viewer refuses cleanly where there is no
//! display), what the tour says a command prints is in its output, and the tour writes
//! nothing outside the git-ignored `out/`.

mod common;
use common::*;

use std::path::Path;
use std::process::Command;
use std::time::Instant;

/// The commands of a tour (the first `sh` block under `heading` in `file`), continuation lines
/// joined, comments kept apart: (command, comment).
fn tour_in(file: &str, heading: &str) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(root().join(file)).unwrap();
    let at = text
        .find(heading)
        .unwrap_or_else(|| panic!("{file}: no {heading}"));
    let block = &text[at..];
    let start = block.find("```sh\n").unwrap() + 6;
    let end = start + block[start..].find("```").unwrap();
    let mut out: Vec<(String, String)> = Vec::new();
    let mut pending = String::new();
    for line in block[start..end].lines() {
        let (code, comment) = match line.find(" #") {
            Some(i) => (&line[..i], line[i + 2..].trim()),
            None => (line, ""),
        };
        let code = code.trim_end();
        if let Some(head) = code.strip_suffix('\\') {
            pending.push_str(head);
            continue;
        }
        pending.push_str(code);
        out.push((
            std::mem::take(&mut pending).trim().to_string(),
            comment.to_string(),
        ));
    }
    out
}

/// The manual's quick tour.
fn tour() -> Vec<(String, String)> {
    tour_in("docs/src/getting-started.md", "## Quick tour")
}

/// The README's tour is the manual's in short: each of its commands is one of the manual's,
/// so running the manual's runs it.
#[test]
fn the_readme_tour_is_part_of_the_manual_s() {
    let short = tour_in("README.md", "## A short tour");
    let long: Vec<String> = tour().into_iter().map(|(c, _)| c).collect();
    assert!(short.len() >= 8, "{short:?}");
    for (c, _) in &short {
        assert!(
            long.contains(c),
            "README's `{c}` is not in the manual's tour"
        );
    }
}

/// The examples under "Example:" / "Examples:" in the help of wishbone and each command.
fn help_examples() -> Vec<String> {
    let help = |args: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_wishbone"))
            .args(args)
            .output()
            .unwrap();
        assert!(o.status.success(), "{args:?}");
        String::from_utf8(o.stdout).unwrap()
    };
    let top = help(&["--help"]);
    let commands: Vec<String> = top
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .map(|l| l.split_whitespace().next().unwrap().to_string())
        .filter(|c| c != "help")
        .collect();
    assert!(commands.len() >= 10, "{commands:?}");
    let mut out = Vec::new();
    for text in std::iter::once(top.clone()).chain(commands.iter().map(|c| help(&[c, "--help"]))) {
        let mut in_examples = false;
        for l in text.lines() {
            if l.starts_with("Example") {
                in_examples = true;
            } else if in_examples && l.starts_with("  wishbone ") {
                out.push(l.trim().replacen("wishbone", "$W", 1));
            } else if !l.trim().is_empty() {
                in_examples = false;
            }
        }
    }
    out
}

/// A scratch folder with the inputs the examples name (scenes refer to `../urdf`, `../cars`,
/// cars to `../tires`).
fn scratch() -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    fn copy(from: &Path, to: &Path) {
        std::fs::create_dir_all(to).unwrap();
        for e in std::fs::read_dir(from).unwrap() {
            let e = e.unwrap();
            let p = e.path();
            if p.is_dir() {
                copy(&p, &to.join(e.file_name()));
            } else {
                std::fs::copy(&p, to.join(e.file_name())).unwrap();
            }
        }
    }
    for d in ["scenes", "urdf", "cars", "studies", "tires"] {
        copy(&root().join(d), &dir.path().join(d));
    }
    dir
}

/// Run one line in `sh` with `$W` the wishbone binary and no display.
fn run(line: &str, dir: &Path) -> (i32, String, String, f64) {
    let t = Instant::now();
    let o = Command::new("sh")
        .arg("-c")
        .arg(format!("W='{}'; {line}", env!("CARGO_BIN_EXE_wishbone")))
        .current_dir(dir)
        .env_remove("DISPLAY")
        .env_remove("WAYLAND_DISPLAY")
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
        t.elapsed().as_secs_f64(),
    )
}

/// Every line exits 0, except the viewer's, which needs a display: then one clear line, exit 2.
fn check(line: &str, code: i32, err: &str) {
    if line.contains("--spawn") {
        assert_eq!(code, 2, "{line}: {err}");
        assert!(err.contains("needs a display"), "{line}: {err}");
        assert_eq!(err.trim().lines().count(), 1, "{line}: {err}");
    } else {
        assert_eq!(code, 0, "{line}: {err}");
    }
}

#[test]
fn the_quick_tour_runs_as_written() {
    // `wishbone fmu` packs the FMU library beside the binary.
    fmu_library();
    let dir = scratch();
    let lines = tour();
    assert!(lines.len() >= 25, "{lines:?}");
    let (first, _) = &lines[0];
    assert!(
        first.starts_with("W=\"cargo run --release --\";"),
        "{first}"
    );
    for (i, (line, comment)) in lines.iter().enumerate() {
        let line = if i == 0 {
            first.split_once(';').unwrap().1.trim()
        } else {
            line.as_str()
        };
        let (code, out, err, secs) = run(line, dir.path());
        eprintln!("{secs:7.1} s  {line}");
        check(line, code, &err);
        // What the tour says a line prints.
        if line.contains("--csv - | head -3") {
            let l: Vec<&str> = out.lines().collect();
            assert!(l.len() == 3 && l[0].starts_with("case,time_s,"), "{out}");
        }
        if comment.contains("table on stdout") {
            assert!(out.contains("metric"), "{line}: {out}");
        }
        if comment.contains("its static position") {
            assert!(
                out.contains("static position") && out.contains("rack: holds"),
                "{out}"
            );
        }
        if comment.contains("metrics as JSON") {
            serde_json::from_str::<serde_json::Value>(&out).expect("JSON on stdout");
        }
    }
    // Nothing outside out/ (git-ignored) is left behind.
    let ignored = std::fs::read_to_string(root().join(".gitignore")).unwrap();
    assert!(
        ignored.lines().any(|l| l.trim() == "/out"),
        "out/ is git-ignored"
    );
    let mut stray: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| !["scenes", "urdf", "cars", "studies", "tires", "out"].contains(&n.as_str()))
        .collect();
    stray.sort();
    assert!(stray.is_empty(), "the tour left {stray:?} outside out/");
    assert!(dir.path().join("out/merged.csv").exists());
}

#[test]
fn every_help_example_runs() {
    fmu_library();
    let dir = scratch();
    std::fs::create_dir_all(dir.path().join("out")).unwrap();
    let lines = help_examples();
    assert!(lines.len() >= 15, "{lines:?}");
    for line in &lines {
        let (code, _, err, secs) = run(line, dir.path());
        eprintln!("{secs:7.1} s  {line}");
        check(line, code, &err);
    }
}
