//! Design studies with compliance: K&C targets (compliance steer, lateral stiffness) met by
//! free bushing rates, checked on the written URDF by `wishbone kc`; a free rate with a
//! closed-form answer; bad compliance studies refused with one line.

mod common;
use common::*;

use std::path::{Path, PathBuf};

use wishbone::experiment::design::{self, Problem, Study};

const BUSHED: &str = "urdf/quarter_car_bushed.urdf";

/// A study file in `dir` from its text; `{ROOT}` is the repository.
fn study_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, text.replace("{ROOT}", &root().display().to_string())).unwrap();
    p
}

/// `wishbone kc FILE --json` at static only: the corner's compliance gradients.
fn kc(urdf: &Path, dir: &Path) -> serde_json::Value {
    let (code, out, err) = wishbone(
        &[
            "kc",
            urdf.to_str().unwrap(),
            "--compliance-points",
            "0",
            "--json",
        ],
        dir,
    );
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    v["wheels"][0]["compliance"].clone()
}

/// The shipped study from the command line meets its targets, and the URDF it writes meets
/// them again when `wishbone kc` measures that file afresh (compliance steer 0.04 ± 0.002
/// deg/kN, lateral stiffness within 2500–4000 N/mm); `wishbone check` accepts the file, and
/// only bushing rates and damping changed in it (no hardpoint is free).
#[test]
fn shipped_compliance_study_writes_a_corner_kc_confirms() {
    let dir = tempfile::tempdir().unwrap();
    let u = dir.path().join("designed.urdf");
    let (code, out, err) = wishbone(
        &[
            "design",
            "studies/compliance_steer.toml",
            "--urdf",
            u.to_str().unwrap(),
            "--json",
        ],
        &root(),
    );
    assert_eq!(code, 0, "{out}{err}");
    let o: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(o["feasible"], true);
    let before = kc(&root().join(BUSHED), dir.path());
    let after = kc(&u, dir.path());
    let steer = after["lateral_steer_deg_per_kn"].as_f64().unwrap();
    let stiff = after["lateral_stiffness_n_per_mm"].as_f64().unwrap();
    println!(
        "compliance steer {:.5} → {steer:.5} deg/kN, lateral stiffness {:.1} → {stiff:.1} N/mm",
        before["lateral_steer_deg_per_kn"].as_f64().unwrap(),
        before["lateral_stiffness_n_per_mm"].as_f64().unwrap()
    );
    assert!(
        (steer - 0.04).abs() <= 0.002,
        "kc on the written corner: {steer} deg/kN"
    );
    assert!((2500.0..=4000.0).contains(&stiff), "{stiff} N/mm");
    // The design's own figures are the file's.
    let reported = o["targets"][0]["values"][0].as_f64().unwrap();
    assert!(
        (reported - steer).abs() < 1e-9,
        "{reported} against {steer}"
    );
    let (code, _, err) = wishbone(&["check", u.to_str().unwrap()], dir.path());
    assert_eq!(code, 0, "{err}");
    let (a, b) = (
        std::fs::read_to_string(root().join(BUSHED)).unwrap(),
        std::fs::read_to_string(&u).unwrap(),
    );
    let changed: Vec<(&str, &str)> = a.lines().zip(b.lines()).filter(|(x, y)| x != y).collect();
    assert_eq!(a.lines().count(), b.lines().count());
    assert!(!changed.is_empty());
    for (x, y) in changed {
        assert!(
            x.contains("<wb:bushing") || x.trim_start().starts_with("radial"),
            "a line other than a bushing's rates changed:\n{x}\n{y}"
        );
    }
}

/// Every rate of every bushing scaled by one factor (`rate = "all"`): the compliance steer
/// goes as 1/factor at small loads (tests/compliance.rs holds the doubling to 1 % when every
/// rate halves), so a target of half the design's compliance steer (measured by `wishbone kc`
/// on the shipped file) has the answer factor 2, and the lateral stiffness at twice the
/// design's the same; the search finds both to 0.25 % (measured 1.99935 and 2.00127: the
/// static preload's geometric stiffness, which does not scale, is the difference).
#[test]
fn a_common_rate_factor_meets_its_closed_form() {
    let dir = tempfile::tempdir().unwrap();
    let c0 = kc(&root().join(BUSHED), dir.path());
    for (q, want) in [
        (
            "lateral_steer_deg_per_kn",
            c0["lateral_steer_deg_per_kn"].as_f64().unwrap() / 2.0,
        ),
        (
            "lateral_stiffness_n_per_mm",
            c0["lateral_stiffness_n_per_mm"].as_f64().unwrap() * 2.0,
        ),
    ] {
        let text = format!(
            "urdf = \"{{ROOT}}/{BUSHED}\"\ntravel_mm = [-50, 50]\npoints = 5\nstarts = 0\n\
             [[free]]\nbushing = [\"lca_front\", \"lca_rear\", \"uca_front\", \"uca_rear\"]\nrate = \"all\"\nfactor = [0.25, 4]\n\
             [[target]]\ncompliance = \"{q}\"\nvalue = {want}\ntolerance = {}\n",
            want.abs() * 1e-4
        );
        let path = study_file(dir.path(), "common.toml", &text);
        let study = Study::load(&path).unwrap();
        let (_, g) = design::corner(&study).unwrap();
        let p = Problem::new(&study, g).unwrap();
        let o = design::solve(&p).unwrap();
        assert!(o.feasible, "{q}");
        let f = o.groups[0].rate.as_ref().unwrap().factor;
        println!("{q} = {want:.6}: factor {f:.6} (closed form 2)");
        assert!((f - 2.0).abs() < 0.005, "{q}: factor {f}");
    }
}

/// Bad compliance studies: one line naming the file and the element, exit 2, nothing written.
#[test]
fn bad_compliance_studies_are_refused_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let head = "urdf = \"{ROOT}/urdf/quarter_car_bushed.urdf\"\ntravel_mm = [-50, 50]\n";
    let rigid = "urdf = \"{ROOT}/urdf/quarter_car_double_wishbone.urdf\"\ntravel_mm = [-50, 50]\n";
    let free = "[[free]]\nbushing = \"lca_front\"\nrate = \"radial\"\nbounds = [2e6, 1e7]\n";
    let target = "[[target]]\ncompliance = \"lateral_steer_deg_per_kn\"\nvalue = 0.05\n";
    let hard = "[[free]]\ncoords = [\"TIEROD_C.z\"]\nbounds_mm = [-10, 10]\n";
    let rate = |body: &str| format!("{head}[[free]]\n{body}\n{target}");
    let cases: Vec<(String, &str)> = vec![
        (rate("bushing = \"lca_middle\"\nrate = \"radial\"\nbounds = [2e6, 1e7]"), "free[0].bushing"),
        (rate("bushing = \"lca_front\"\nrate = \"sideways\"\nbounds = [2e6, 1e7]"), "free[0].rate"),
        (rate("bushing = \"lca_front\"\nrate = \"radial\"\nbounds = [0, 1e7]"), "free[0].bounds"),
        (rate("bushing = \"lca_front\"\nrate = \"radial\"\nbounds = [-1e6, 1e7]"), "free[0].bounds"),
        (rate("bushing = \"lca_front\"\nrate = \"radial\"\nbounds = [nan, 1e7]"), "free[0].bounds"),
        (rate("bushing = \"lca_front\"\nrate = \"radial\"\nbounds = [6e6, 1e7]"), "free[0].bounds"),
        (rate("bushing = \"lca_front\"\nrate = \"radial\"\nfactor = [0, 2]"), "free[0].factor"),
        (rate("bushing = \"lca_front\"\nrate = \"radial\"\nfactor = [nan, 2]"), "free[0].factor"),
        (rate("bushing = [\"lca_front\", \"lca_rear\"]\nrate = \"radial\"\nbounds = [2e6, 1e7]"), "free[0].bounds"),
        (rate("bushing = \"lca_front\"\nrate = \"radial\""), "free[0].bounds"),
        (format!("{head}{free}{free}{target}"), "two [[free]] groups"),
        (format!("{head}{free}[[target]]\ncompliance = \"lateral_wobble\"\nvalue = 0\n"), "target[0].compliance"),
        (format!("{head}{free}[[target]]\ncompliance = \"lateral_steer_deg_per_kn\"\nslope = 0\n"), "target[0].slope"),
        (format!("{head}{free}[[target]]\ncompliance = \"lateral_steer_deg_per_kn\"\nvalue = nan\n"), "target[0].value"),
        (format!("{head}{free}[[target]]\ncompliance = \"lateral_steer_deg_per_kn\"\ncurve = \"toe_deg\"\nvalue = 0\n"), "target[0].compliance"),
        (format!("{head}{free}[[target]]\ncompliance = \"lateral_steer_deg_per_kn\"\nvalue = 0\nat_mm = 90\n"), "target[0].at_mm"),
        (format!("{rigid}{hard}{target}"), "target[0].compliance"),
        (format!("{rigid}{free}{target}"), "free[0].bushing"),
    ];
    for (i, (text, names)) in cases.iter().enumerate() {
        let study = study_file(dir.path(), &format!("bad{i}.toml"), text);
        let out = dir.path().join(format!("bad{i}.urdf"));
        let (code, stdout, stderr) = wishbone(
            &[
                "design",
                study.to_str().unwrap(),
                "--urdf",
                out.to_str().unwrap(),
            ],
            dir.path(),
        );
        println!("case {i}: {}", stderr.trim());
        assert_eq!(code, 2, "case {i}: {stdout}{stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "case {i}: {stderr}");
        assert!(
            stderr.contains(names),
            "case {i}: wanted {names} in {stderr}"
        );
        assert!(
            stderr.contains(&format!("bad{i}.toml")),
            "case {i}: the file is not named: {stderr}"
        );
        assert!(!stderr.contains("panicked"));
        assert!(!out.exists(), "case {i}: an output was written");
    }
}

/// The corner `studies/bump_steer.toml` writes moves both tie-rod ends, its rod's centre of
/// mass left off the new line: the K&C rig holds the rod's spin about its line idle, so
/// `wishbone kc` reports it (it refused it before: force residual 3.4e-4 N) with no
/// compliance to speak of on that rigid corner.
#[test]
fn kc_runs_on_the_corner_the_bump_steer_study_writes() {
    let dir = tempfile::tempdir().unwrap();
    let u = dir.path().join("bs.urdf");
    let (code, out, err) = wishbone(
        &[
            "design",
            "studies/bump_steer.toml",
            "--urdf",
            u.to_str().unwrap(),
        ],
        &root(),
    );
    assert_eq!(code, 0, "{out}{err}");
    let c = kc(&u, dir.path());
    let steer = c["lateral_steer_deg_per_kn"].as_f64().unwrap();
    assert!(steer.abs() < 1e-6, "{steer} deg/kN on a rigid corner");
}

/// The URDF writer on bushings as a user may write them: one without a name (the reader calls
/// it `lower_pivot_bushing`) and one given by a force–deflection table; both rates free. The
/// written file's `<wb:bushing>`s read back with the designed rates, and `wishbone kc` on it
/// gives the study's own compliance steer to 1e-9 deg/kN.
#[test]
fn unnamed_and_tabled_bushings_are_written_as_designed() {
    let dir = tempfile::tempdir().unwrap();
    let text = std::fs::read_to_string(root().join(BUSHED)).unwrap();
    let text = text
        .replacen("<wb:bushing name=\"lca_front\" ", "<wb:bushing ", 1)
        .replacen(
            "radial=\"1.5e6\" axial=\"3e5\"",
            "radial_table=\"0 0, 0.001 1500, 0.002 3200\" axial=\"3e5\"",
            1,
        );
    assert!(text.contains("radial_table"));
    let urdf = dir.path().join("corner.urdf");
    std::fs::write(&urdf, &text).unwrap();
    let study = study_file(
        dir.path(),
        "s.toml",
        "urdf = \"corner.urdf\"\ntravel_mm = [-50, 50]\npoints = 5\nstarts = 0\n\
         [[free]]\nbushing = \"lower_pivot_bushing\"\nrate = \"radial\"\nbounds = [2.5e6, 1e7]\n\
         [[free]]\nbushing = \"lca_rear\"\nrate = \"radial\"\nfactor = [0.5, 4]\n\
         [[target]]\ncompliance = \"lateral_steer_deg_per_kn\"\nvalue = 0.06\ntolerance = 0.002\n",
    );
    let u = dir.path().join("designed.urdf");
    let (code, out, err) = wishbone(
        &[
            "design",
            study.to_str().unwrap(),
            "--urdf",
            u.to_str().unwrap(),
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{out}{err}");
    let o: serde_json::Value = serde_json::from_str(&out).unwrap();
    let reported = o["targets"][0]["values"][0].as_f64().unwrap();
    let m = wishbone::model::urdf::load(&u).unwrap();
    let (front, rear) = (&m.bushings[0], &m.bushings[1]);
    assert_eq!(front.name, "lower_pivot_bushing");
    use wishbone::model::bushing::Direction;
    let f = o["groups"][0]["rate"]["rate"].as_f64().unwrap();
    assert!((front.rate(Direction::Radial) - f).abs() <= 1e-8 * f, "{f}");
    let factor = o["groups"][1]["rate"]["factor"].as_f64().unwrap();
    let rate = rear.rate(Direction::Radial);
    assert!(
        (rate - 1.5e6 * factor).abs() <= 1e-6 * rate,
        "{rate} against {factor}"
    );
    assert!(std::fs::read_to_string(&u)
        .unwrap()
        .contains("radial_table=\"0 0, 0.001 "));
    let steer = kc(&u, dir.path())["lateral_steer_deg_per_kn"]
        .as_f64()
        .unwrap();
    assert!(
        (steer - reported).abs() < 1e-9,
        "{steer} against {reported}"
    );
    assert!((steer - 0.06).abs() <= 0.002, "{steer}");
}
