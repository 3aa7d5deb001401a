//! Outputs that respect their target: a regular file is replaced atomically, a device, FIFO
//! or symlink is written in place and left as it was, `-` is stdout (the table then goes to
//! stderr), a directory or an input file is refused.

mod common;
use common::*;

use std::os::unix::fs::FileTypeExt;

const SCENE: &str = "scenes/seed001_quarter_step.toml";

fn scene() -> String {
    root().join(SCENE).display().to_string()
}

/// `--csv -` writes the tidy CSV to stdout and the metrics table to stderr.
#[test]
fn a_dash_is_stdout() {
    let dir = tempfile::tempdir().unwrap();
    let s = scene();
    let (code, out, err) = wishbone(&["simulate", &s, "--csv", "-"], dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(
        out.starts_with("case,time_s,"),
        "{}",
        &out[..out.len().min(200)]
    );
    assert!(out.lines().count() > 1000, "every sample on stdout");
    assert!(
        err.contains("rms_body_az_mps2"),
        "the table on stderr: {err}"
    );
    assert_eq!(
        std::fs::read_dir(dir.path()).unwrap().count(),
        0,
        "no file named '-'"
    );
    // Two outputs cannot share stdout.
    let (code, _, err) = wishbone(&["simulate", &s, "--csv", "-", "--json"], dir.path());
    assert_eq!(code, 2);
    assert!(err.contains("all want stdout"), "{err}");
}

/// `/dev/stdout` (a symlink to the process's stdout) stays a link: the data reaches stdout.
#[test]
fn dev_stdout_is_written_in_place() {
    let dev = std::path::Path::new("/dev/stdout");
    let before = std::fs::symlink_metadata(dev).unwrap().file_type();
    let dir = tempfile::tempdir().unwrap();
    let (code, out, err) = wishbone(&["simulate", &scene(), "--csv", "/dev/stdout"], dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("case,time_s,"), "the CSV reached stdout");
    let after = std::fs::symlink_metadata(dev).unwrap().file_type();
    assert_eq!(before.is_symlink(), after.is_symlink());
    assert!(
        !after.is_file(),
        "/dev/stdout was replaced by a regular file"
    );
}

/// A FIFO gets the CSV through it and is still a FIFO afterwards.
#[test]
fn a_fifo_is_written_in_place() {
    let dir = tempfile::tempdir().unwrap();
    let fifo = dir.path().join("pipe");
    let st = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(st.success());
    let f2 = fifo.clone();
    let reader = std::thread::spawn(move || std::fs::read_to_string(&f2).unwrap());
    let (code, _, err) = wishbone(
        &["simulate", &scene(), "--csv", fifo.to_str().unwrap()],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let text = reader.join().unwrap();
    assert!(
        text.starts_with("case,time_s,"),
        "the CSV came through the FIFO"
    );
    let ft = std::fs::symlink_metadata(&fifo).unwrap().file_type();
    assert!(ft.is_fifo(), "the FIFO is still a FIFO");
}

/// A symlink to a regular file: the file gets the new contents, the link stays a link.
#[test]
fn a_symlink_keeps_its_link() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::write(d.join("real.csv"), "old\n").unwrap();
    std::os::unix::fs::symlink("real.csv", d.join("link.csv")).unwrap();
    let (code, _, err) = wishbone(&["simulate", &scene(), "--csv", "link.csv"], d);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::symlink_metadata(d.join("link.csv"))
        .unwrap()
        .file_type()
        .is_symlink());
    let text = std::fs::read_to_string(d.join("real.csv")).unwrap();
    assert!(text.starts_with("case,time_s,"), "the target has the CSV");
    // A dangling link: the target is created through it.
    std::os::unix::fs::symlink("new.csv", d.join("dangling.csv")).unwrap();
    let (code, _, err) = wishbone(&["simulate", &scene(), "--csv", "dangling.csv"], d);
    assert_eq!(code, 0, "{err}");
    assert!(std::fs::read_to_string(d.join("new.csv"))
        .unwrap()
        .starts_with("case,"));
}

/// A directory, or one of the run's own input files, is refused with one line, exit 2, and
/// left untouched.
#[test]
fn a_directory_or_an_input_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("out")).unwrap();
    let (code, _, err) = wishbone(&["simulate", &scene(), "--csv", "out"], d);
    assert_eq!(code, 2);
    assert!(
        err.contains("out") && err.contains("is a directory"),
        "{err}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    let text = std::fs::read_to_string(root().join(SCENE)).unwrap();
    std::fs::write(d.join("s.toml"), &text).unwrap();
    for flag in ["--csv", "--plot"] {
        let (code, _, err) = wishbone(&["simulate", "s.toml", flag, "s.toml"], d);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("is one of this run's input files"), "{err}");
        assert_eq!(std::fs::read_to_string(d.join("s.toml")).unwrap(), text);
    }
}

/// An unknown name in `--signals` is refused, naming the valid ones.
#[test]
fn unknown_signals_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = wishbone(
        &[
            "simulate",
            &scene(),
            "--plot",
            "p.png",
            "--signals",
            "body_z_m,no_such_signal",
        ],
        dir.path(),
    );
    assert_eq!(code, 2);
    assert!(
        err.contains("'no_such_signal' is not a signal") && err.contains("body_z_m"),
        "{err}"
    );
    assert!(!dir.path().join("p.png").exists());
}
