//! Helpers shared by the integration tests.
#![allow(dead_code)]

use std::path::{Path, PathBuf};

use wishbone::experiment::simulate;
use wishbone::record::Record;
use wishbone::scene::Scene;

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Load a scene (path relative to the repository) and run the named case.
pub fn run_case(scene: &str, case: &str, sets: &[&str]) -> simulate::CaseResult {
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let sc = Scene::load(&root().join(scene), &sets).expect("scene loads");
    let c = sc
        .cases
        .iter()
        .find(|c| c.name == case)
        .expect("case exists");
    simulate::run_case(c).expect("case runs")
}

/// A fixture CSV: header and rows.
pub fn fixture(name: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let p = root().join("tests/reference/fixtures").join(name);
    read_csv(&p)
}

pub fn read_csv(p: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(p).expect("fixture readable");
    let head: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|rec| {
            rec.unwrap()
                .iter()
                .map(|s| s.parse::<f64>().unwrap())
                .collect()
        })
        .collect();
    (head, rows)
}

/// Largest |wishbone − reference| of `signal` over the fixture's times (skipping `skip`).
pub fn max_error(
    rec: &Record,
    head: &[String],
    rows: &[Vec<f64>],
    signal: &str,
    skip: &[f64],
) -> f64 {
    let col = head
        .iter()
        .position(|h| h == signal)
        .expect("fixture column");
    let ours = rec.get(signal).expect("signal recorded");
    let dt = rec.time[1] - rec.time[0];
    let mut worst = 0.0f64;
    for row in rows {
        let t = row[0];
        if skip.iter().any(|s| (s - t).abs() < 1e-9) {
            continue;
        }
        let k = (t / dt).round() as usize;
        assert!((rec.time[k] - t).abs() < 1e-9, "time grid mismatch at {t}");
        worst = worst.max((ours[k] - row[col]).abs());
    }
    worst
}

/// Run the binary in `dir`: exit code, stdout, stderr.
pub fn wishbone(args: &[&str], dir: &Path) -> (i32, String, String) {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_wishbone"))
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// RMS of a − b over the peak-to-peak of a (the reference).
pub fn nrmse(a: &[f64], b: &[f64]) -> f64 {
    let rms =
        (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / a.len() as f64).sqrt();
    let (lo, hi) = a
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    rms / (hi - lo)
}

/// ROS check_urdf, installed by scripts/test; under CI its absence is a failure.
pub fn check_urdf() -> Option<&'static str> {
    if std::process::Command::new("check_urdf")
        .arg("--help")
        .output()
        .is_ok()
    {
        return Some("check_urdf");
    }
    assert!(
        std::env::var("CI").is_err(),
        "check_urdf is missing under CI: scripts/test installs liburdfdom-tools"
    );
    eprintln!("check_urdf not installed: skipped outside CI (run scripts/test to install it)");
    None
}

/// A corner with its coilover's damping and its tyre's damping at zero (separate damper
/// elements are left as they are).
pub fn undamped(
    mut m: wishbone::model::mechanism::Mechanism,
) -> wishbone::model::mechanism::Mechanism {
    use wishbone::model::mechanism::Rate;
    if let Some(c) = m.coilover.as_mut() {
        c.rate = match c.rate {
            Rate::AtWheel { stiffness, .. } => Rate::AtWheel {
                stiffness,
                damping: 0.0,
            },
            Rate::AtSpring { stiffness, .. } => Rate::AtSpring {
                stiffness,
                damping: 0.0,
            },
        };
    }
    if let Some(t) = m.tire.as_mut() {
        t.damping = 0.0;
    }
    m
}

/// The car's tyre loads at its start against its statics', each within 1e-3 of its own.
pub fn assert_start_loads(start: &[f64; 4], statics: &[f64; 4]) {
    for k in 0..4 {
        assert!(
            // The statics and the plant's first step balance the same forces: measured 1e-8 N.
            (start[k] - statics[k]).abs() < 1e-6,
            "tyre {k}: {} N at the start against {} N",
            start[k],
            statics[k]
        );
    }
}

/// The energy drift of an undamped run, measured as the change of the mean energy from the
/// first second after the excitation (0.01–1.01 s) to the time after `last_from_s` s, against
/// the energy of the motion (the first record's, the static energy, taken away): symplectic
/// schemes oscillate about their energy, so means and not samples.
pub struct EnergyDrift {
    last_from_s: f64,
    at_rest: Option<f64>,
    first: (f64, f64),
    last: (f64, f64),
}

impl EnergyDrift {
    pub fn new(last_from_s: f64) -> Self {
        EnergyDrift {
            last_from_s,
            at_rest: None,
            first: (0.0, 0.0),
            last: (0.0, 0.0),
        }
    }

    /// The energy `e` (J) at time `t` (s).
    pub fn record(&mut self, t: f64, e: f64) {
        self.at_rest.get_or_insert(e);
        if t > 0.01 && t <= 1.01 {
            self.first = (self.first.0 + e, self.first.1 + 1.0);
        }
        if t > self.last_from_s {
            self.last = (self.last.0 + e, self.last.1 + 1.0);
        }
    }

    /// The energy of the motion (J), the mean energy's change (J) and that change relative to
    /// the motion's.
    pub fn result(&self) -> (f64, f64, f64) {
        let (a, b) = (self.first.0 / self.first.1, self.last.0 / self.last.1);
        let motion = a - self.at_rest.unwrap_or(f64::NAN);
        (motion, b - a, (b - a) / motion)
    }
}

/// What a car standing still shows: its tyre loads at the first record (N: fl, fr, rl, rr) and
/// the largest drift of its heave, pitch, roll and two corners' deflections from the start (m,
/// rad) over every record.
#[derive(Debug, Default)]
pub struct Stillness {
    pub start_loads: Option<[f64; 4]>,
    pub drift: f64,
}

impl Stillness {
    pub fn record(&mut self, p: &dyn wishbone::plant::Plant) {
        let sig = |name: &str| {
            let i = p.signals().iter().position(|s| s == name).unwrap();
            p.signal(i)
        };
        self.start_loads.get_or_insert_with(|| {
            ["fl", "fr", "rl", "rr"].map(|c| sig(&format!("{c}_tire_force_n")))
        });
        for s in [
            "heave_m",
            "pitch_rad",
            "roll_rad",
            "fl_susp_defl_m",
            "rr_susp_defl_m",
        ] {
            self.drift = self.drift.max(sig(s).abs());
        }
    }
}

/// The closed form of a wheel of loaded radius `r` rolling onto a step of height `h`: its
/// centre's rise (m) with the edge `d` m ahead of it, max(0, h + √(r² − d²) − r); `h` once past.
pub fn step_envelope(h: f64, r: f64, d: f64) -> f64 {
    if d <= 0.0 {
        h
    } else {
        (h + (r * r - d * d).max(0.0).sqrt() - r).max(0.0)
    }
}

/// mdBook, installed by scripts/test (on PATH, or in the tools cache beside the build
/// directory); under CI its absence is a failure.
pub fn mdbook() -> Option<PathBuf> {
    let cached = PathBuf::from("/var/cache/wishbone/mdbook/bin/mdbook");
    for c in [PathBuf::from("mdbook"), cached] {
        if std::process::Command::new(&c)
            .arg("--version")
            .output()
            .map(|o| o.status.success())
            .unwrap_or(false)
        {
            return Some(c);
        }
    }
    assert!(
        std::env::var("CI").is_err(),
        "mdbook is missing under CI: scripts/test installs it (cargo install mdbook)"
    );
    eprintln!("mdbook not installed: skipped outside CI (run scripts/test to install it)");
    None
}

/// A plant's signal now, by name.
pub fn sig<P: wishbone::plant::Plant + ?Sized>(p: &P, name: &str) -> f64 {
    let i = p
        .signals()
        .iter()
        .position(|s| s == name)
        .unwrap_or_else(|| panic!("no signal {name}"));
    p.signal(i)
}

/// RMS of x − reference over the reference's standard deviation (the accuracy figures'
/// normalisation for a short event: stricter than the peak-to-peak's).
pub fn nrmse_std(reference: &[f64], x: &[f64]) -> f64 {
    assert_eq!(reference.len(), x.len());
    let n = x.len() as f64;
    let rms = (reference
        .iter()
        .zip(x)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        / n)
        .sqrt();
    let mean = reference.iter().sum::<f64>() / n;
    rms / (reference.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n).sqrt()
}

/// The FMU library beside the wishbone executable, built by cargo with the same profile and
/// build directory (`cargo build --release -p wishbone-fmu`, what `cargo build --release`
/// builds too).
pub fn fmu_library() -> PathBuf {
    let mut cargo = std::process::Command::new(env!("CARGO"));
    cargo
        .args(["build", "--release", "--quiet", "-p", "wishbone-fmu"])
        .current_dir(root());
    // Not the variables cargo sets for running a test: build scripts (ring's) that read
    // CARGO_MANIFEST_DIR would see a change and rebuild half the graph.
    for (k, _) in std::env::vars_os() {
        let k = k.to_string_lossy();
        let ours = ["CARGO_PKG_", "CARGO_BIN_EXE_", "CARGO_MANIFEST_"]
            .iter()
            .any(|p| k.starts_with(p))
            || [
                "CARGO_CRATE_NAME",
                "CARGO_PRIMARY_PACKAGE",
                "CARGO_TARGET_TMPDIR",
                "CARGO_BIN_NAME",
                "OUT_DIR",
            ]
            .contains(&k.as_ref());
        if ours {
            cargo.env_remove(k.as_ref());
        }
    }
    let out = cargo.output().expect("cargo runs");
    assert!(
        out.status.success(),
        "building the FMU library failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let lib = Path::new(env!("CARGO_BIN_EXE_wishbone"))
        .parent()
        .unwrap()
        .join("libwishbone_fmu.so");
    assert!(lib.is_file(), "{} was not built", lib.display());
    lib
}

/// A corner's mechanism from its URDF (path relative to the repository).
pub fn mech(file: &str) -> wishbone::model::mechanism::Mechanism {
    wishbone::model::urdf::load(&root().join(file)).expect("URDF loads")
}

/// Step a plant through a road for `n` steps of `dt` with the library's one stepping loop
/// (jumps at their instant, divergence guards), calling `f` after each step.
pub fn run<P: wishbone::plant::Plant + ?Sized>(
    p: &mut P,
    road: &wishbone::road::WheelRoad,
    dt: f64,
    n: usize,
    mut f: impl FnMut(usize, &P),
) {
    use wishbone::experiment::simulate::{step_loop, At};
    step_loop(p, road, dt, n, &mut [], |at, _, p, _| {
        if let At::Step(k) = at {
            f(k, p);
        }
        Ok(())
    })
    .expect("the run completes");
}
