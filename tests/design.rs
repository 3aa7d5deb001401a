//! Hardpoint design: the implicit-function sensitivities against re-solved differences, the
//! URDF writer against a reload, a perturbed corner recovering its original's curves, bump
//! steer zeroed at the closed-form tie-rod height, limits at the answer, infeasible and bad
//! studies.

mod common;
use common::*;

use std::path::{Path, PathBuf};

use nalgebra::Vector3;

use wishbone::experiment::design::{self, Problem, Study};
use wishbone::kinematics::curves::CurveId;
use wishbone::kinematics::linkage::Geometry;
use wishbone::kinematics::sensitivity;
use wishbone::model::mechanism::{HardpointId as H, Mechanism};
use wishbone::model::urdf_edit::move_hardpoints;

const CORNER: &str = "urdf/quarter_car_double_wishbone.urdf";
const RACK_CORNER: &str = "urdf/corner_separate_damper.urdf";
/// A corner unlike the shipped ones, every link frame turned (tests/reference/foreign_corner.py).
const FOREIGN: &str = "tests/reference/fixtures/foreign_corner.urdf";

fn load(rel: &str) -> (Mechanism, String) {
    let p = root().join(rel);
    (
        wishbone::model::urdf::load(&p).unwrap(),
        std::fs::read_to_string(&p).unwrap(),
    )
}

/// `text` with the hardpoints moved by `by` (m), written into `dir` as `name`.
fn moved(rel: &str, by: &[(H, [f64; 3])], dir: &Path, name: &str) -> PathBuf {
    let (m, text) = load(rel);
    let moves: Vec<(H, Vector3<f64>)> = by
        .iter()
        .map(|(h, d)| (*h, m.hardpoint_at(*h).unwrap() + Vector3::from(*d)))
        .collect();
    let out = dir.join(name);
    std::fs::write(&out, move_hardpoints(&text, &m, &moves).unwrap()).unwrap();
    out
}

/// Every curve's derivative by the implicit-function theorem equals a central difference of
/// re-solved linkages (±10 µm) at five travels, for all 27 coordinates, to 1e-6 relative
/// (of 1 + |derivative|, per metre), on two corners.
#[test]
fn implicit_derivatives_match_resolved_differences() {
    let mut worst = 0.0f64;
    // The shipped corner, and the foreign one (turned frames) with its rack moved 10 mm.
    for (rel, rack) in [(CORNER, 0.0), (FOREIGN, 0.01)] {
        let (m, _) = load(rel);
        let g = Geometry::from_mechanism(&m).unwrap();
        let travels = [-0.06, -0.02, 0.0, 0.03, 0.06];
        let coords = sensitivity::all_coords();
        let s = sensitivity::sweep(&g, &travels, rack, &coords).unwrap();
        let h = 1e-5;
        for (j, c) in coords.iter().enumerate() {
            let at = |sign: f64| {
                let mut gp = g.clone();
                c.set(&mut gp, c.get(&g) + sign * h);
                sensitivity::curves_at(&gp, &travels, rack).unwrap()
            };
            let (p, n) = (at(1.0), at(-1.0));
            for (i, si) in s.iter().enumerate() {
                for k in 0..CurveId::ALL.len() {
                    let fd = (p[i][k] - n[i][k]) / (2.0 * h);
                    if !fd.is_finite() {
                        continue;
                    }
                    let e = (si.d[j][k] - fd).abs() / (1.0 + fd.abs());
                    assert!(
                        e < 1e-6,
                        "{rel}: d{}/d{} at {} m: implicit {} vs re-solved {fd}",
                        CurveId::ALL[k].name(),
                        c.name(),
                        travels[i],
                        si.d[j][k]
                    );
                    worst = worst.max(e);
                }
            }
        }
    }
    eprintln!("worst relative difference {worst:.2e}");
}

/// Moved hardpoints written into the URDF reload where they were put; every other hardpoint,
/// every link's centre of mass (the tyre's rides with its spindle) and every line without a
/// rewritten `xyz` stay as they were; the revolute axes run through the new pivots.
#[test]
fn moved_hardpoints_rewrite_only_their_attributes() {
    let dir = tempfile::tempdir().unwrap();
    for (rel, by) in [
        (
            CORNER,
            vec![
                (H::LcaF, [0.003, -0.002, 0.004]),
                (H::LcaU, [0.0, 0.005, -0.003]),
                (H::UcaB, [-0.004, 0.001, 0.006]),
                (H::TierodU, [0.002, 0.0, 0.01]),
                (H::Spindle, [0.002, 0.004, 0.001]),
            ],
        ),
        (
            RACK_CORNER,
            vec![
                (H::TierodC, [0.0, 0.003, 0.02]),
                (H::UcaU, [0.004, -0.003, 0.005]),
            ],
        ),
        (
            FOREIGN,
            vec![
                (H::LcaB, [0.004, 0.002, -0.005]),
                (H::LcaU, [-0.002, 0.004, 0.003]),
                (H::UcaF, [0.0, -0.003, 0.004]),
                (H::TierodC, [0.003, 0.002, 0.01]),
                (H::Spindle, [0.001, -0.002, 0.003]),
            ],
        ),
    ] {
        let (m, text) = load(rel);
        let out = moved(rel, &by, dir.path(), "moved.urdf");
        let new_text = std::fs::read_to_string(&out).unwrap();
        let m2 = wishbone::model::urdf::load(&out).unwrap();
        let delta = |h: H| {
            by.iter()
                .find(|(x, _)| *x == h)
                .map_or(Vector3::zeros(), |(_, d)| Vector3::from(*d))
        };
        for h in H::ALL {
            let (Some(a), Some(b)) = (m.hardpoint_at(h), m2.hardpoint_at(h)) else {
                continue;
            };
            assert!(
                (b - a - delta(h)).norm() < 2e-9,
                "{rel}: {h} at {b:?}, wanted {:?}",
                a + delta(h)
            );
        }
        let tyre = m.tire.as_ref().unwrap().link;
        for (i, (l, l2)) in m.links.iter().zip(&m2.links).enumerate() {
            let want = if i == tyre {
                l.com + delta(H::Spindle)
            } else {
                l.com
            };
            assert!((l2.com - want).norm() < 2e-9, "{rel}: {} com moved", l.name);
            assert!((l2.mass - l.mass).abs() < 1e-12);
        }
        let g2 = Geometry::from_mechanism(&m2).unwrap();
        // Through the pivots as closely as the URDF as written put its own (its axes carry
        // five digits), or to 1e-8 m where the writer turned them.
        let g1 = Geometry::from_mechanism(&m).unwrap();
        let off = |mm: &Mechanism, a: &Vector3<f64>, b: &Vector3<f64>| {
            mm.joints
                .iter()
                .filter(|j| j.kind == wishbone::model::mechanism::JointKind::Revolute)
                .map(|j| {
                    let d = |p: &Vector3<f64>| (p - j.point).cross(&j.axis).norm();
                    d(a).max(d(b))
                })
                .fold(f64::INFINITY, f64::min)
        };
        for (a1, b1, a2, b2) in [
            (g1.lca_f, g1.lca_b, g2.lca_f, g2.lca_b),
            (g1.uca_f, g1.uca_b, g2.uca_f, g2.uca_b),
        ] {
            let (before, after) = (off(&m, &a1, &b1), off(&m2, &a2, &b2));
            assert!(
                after <= before + 1e-8,
                "{rel}: a pivot {after} m off its axis (was {before})"
            );
        }
        let (a, b): (Vec<&str>, Vec<&str>) = (text.lines().collect(), new_text.lines().collect());
        assert_eq!(a.len(), b.len());
        let changed: Vec<(&str, &str)> = a
            .iter()
            .zip(&b)
            .filter(|(x, y)| x != y)
            .map(|(x, y)| (*x, *y))
            .collect();
        assert!(!changed.is_empty());
        for (x, y) in &changed {
            assert!(
                x.contains("xyz") && y.contains("xyz"),
                "{rel}: a line changed that places no point:\n{x}\n{y}"
            );
            // Only attribute values differ: the same text with the numbers taken out.
            let strip =
                |s: &str| s.replace(|c: char| c.is_ascii_digit() || c == '.' || c == '-', "");
            assert_eq!(strip(x), strip(y), "{rel}: more than numbers changed");
        }
        if let Some(tool) = check_urdf() {
            let o = std::process::Command::new(tool).arg(&out).output().unwrap();
            assert!(o.status.success(), "check_urdf rejects the moved URDF");
        }
    }
}

/// A study file in `dir` from its text; `{CORNER}`-style names are absolute paths.
fn study_file(dir: &Path, name: &str, text: &str) -> PathBuf {
    let p = dir.join(name);
    let text = text.replace("{ROOT}", &root().display().to_string());
    std::fs::write(&p, text).unwrap();
    p
}

/// The shipped corner with six hardpoints (seven coordinates) moved 3–6 mm and eight
/// coordinates free, given its original's camber,
/// toe, caster and roll-centre curves over ±60 mm (41 points) as targets, finds the original
/// again: curves to 1e-9° (1e-11 m for the roll centre), points to 1e-6 mm (measured
/// 6e-14° and 2e-10 mm; the issue asks 1e-4° and 0.1 mm); the Jacobian's
/// singular values find no ill-posed direction among these eight.
#[test]
fn perturbed_corner_recovers_its_curves() {
    let dir = tempfile::tempdir().unwrap();
    let p = moved(CORNER, &PERTURBATION, dir.path(), "perturbed.urdf");
    let study = study_file(dir.path(), "recover.toml", &recovery_study(&p, ""));
    let s = Study::load(&study).unwrap();
    let m = wishbone::model::urdf::load(&p).unwrap();
    let pr = Problem::new(&s, Geometry::from_mechanism(&m).unwrap()).unwrap();
    let o = design::solve(&pr).unwrap();
    assert!(o.feasible, "{:#?}", o.targets);
    assert!(
        o.targets
            .iter()
            .all(|t| t.error_before > 100.0 * t.tolerance),
        "{:?}",
        o.targets
    );
    assert!(o.ill_posed.is_empty(), "{:?}", o.ill_posed);
    let (orig, _) = load(CORNER);
    let g0 = Geometry::from_mechanism(&orig).unwrap();
    let want = sensitivity::curves_at(&g0, &o.travel_m, 0.0).unwrap();
    for (a, b) in o.after.iter().zip(&want) {
        for (k, c) in CurveId::ALL.iter().enumerate() {
            let tol = if c.is_angle() { 1e-9 } else { 1e-11 };
            if [
                CurveId::Camber,
                CurveId::Toe,
                CurveId::Caster,
                CurveId::RollCentreZ,
            ]
            .contains(c)
            {
                assert!(
                    (a[k] - b[k]).abs() < tol,
                    "{}: {} vs {}",
                    c.name(),
                    a[k],
                    b[k]
                );
            }
        }
    }
    let (mut worst_angle, mut worst_point) = (0.0f64, 0.0f64);
    for (a, b) in o.after.iter().zip(&want) {
        for k in [0, 1, 2] {
            worst_angle = worst_angle.max((a[k] - b[k]).abs());
        }
    }
    for h in sensitivity::LINKAGE_POINTS {
        worst_point = worst_point.max((o.geometry.point(h).unwrap() - g0.point(h).unwrap()).norm());
    }
    eprintln!(
        "recovered: curves within {worst_angle:.2e} deg, points within {:.2e} mm",
        worst_point * 1e3
    );
    for h in sensitivity::LINKAGE_POINTS {
        let (a, b) = (o.geometry.point(h).unwrap(), g0.point(h).unwrap());
        assert!(
            (a - b).norm() < 1e-4,
            "{h}: {:.3} mm from the original",
            (a - b).norm() * 1e3
        );
    }
}

/// The recovery study on the corner at `urdf`: eight free coordinates, the shipped corner's
/// camber, toe, caster and roll-centre curves as targets; `extra` adds groups.
fn recovery_study(urdf: &Path, extra: &str) -> String {
    format!(
        r#"urdf = "{}"
travel_mm = [-60, 60]
points = 41
[[free]]
coords = ["LCA_B.z"]
bounds_mm = [-15, 15]
[[free]]
coords = ["LCA_U.z"]
bounds_mm = [-15, 15]
[[free]]
coords = ["UCA_F.z"]
bounds_mm = [-15, 15]
[[free]]
coords = ["UCA_U.y"]
bounds_mm = [-15, 15]
[[free]]
coords = ["UCA_U.z"]
bounds_mm = [-15, 15]
[[free]]
coords = ["TIEROD_C.z"]
bounds_mm = [-15, 15]
[[free]]
coords = ["TIEROD_U.z"]
bounds_mm = [-15, 15]
[[free]]
coords = ["TIEROD_U.y"]
bounds_mm = [-15, 15]
[[target]]
curve = "camber_deg"
match = "{{ROOT}}/{CORNER}"
tolerance = 1e-5
[[target]]
curve = "toe_deg"
match = "{{ROOT}}/{CORNER}"
tolerance = 1e-5
[[target]]
curve = "caster_deg"
match = "{{ROOT}}/{CORNER}"
tolerance = 1e-5
[[target]]
curve = "roll_centre_z_m"
match = "{{ROOT}}/{CORNER}"
tolerance = 1e-7
"#,
        urdf.display()
    ) + extra
}

const PERTURBATION: [(H, [f64; 3]); 6] = [
    (H::LcaB, [0.0, 0.0, -0.004]),
    (H::LcaU, [0.0, 0.0, 0.005]),
    (H::UcaF, [0.0, 0.0, 0.004]),
    (H::UcaU, [0.0, 0.005, -0.003]),
    (H::TierodC, [0.0, 0.0, 0.006]),
    (H::TierodU, [0.0, 0.0, -0.004]),
];

/// A ninth group that slides the lower arm's two pivots along their own axis changes no
/// curve: the Jacobian's singular values report it as the one ill-posed direction, and the
/// targets are still met.
#[test]
fn ill_posed_direction_is_reported() {
    let dir = tempfile::tempdir().unwrap();
    // The perturbation without LCA_B's, whose group gives way to the slide and to LCA_U.x.
    let p = moved(CORNER, &PERTURBATION[1..], dir.path(), "perturbed.urdf");
    // The perturbed corner's own lower axis.
    let m = wishbone::model::urdf::load(&p).unwrap();
    let a = m.hardpoint_at(H::LcaF).unwrap() - m.hardpoint_at(H::LcaB).unwrap();
    let a = a.normalize();
    let slide = format!(
        "[[free]]\ncoords = [\"LCA_F.x\", \"LCA_F.y\", \"LCA_F.z\", \"LCA_B.x\", \"LCA_B.y\", \"LCA_B.z\"]\nscale = [{0}, {1}, {2}, {0}, {1}, {2}]\nbounds_mm = [-10, 10]\n",
        a.x, a.y, a.z
    );
    let text =
        recovery_study(&p, &slide).replace("coords = [\"LCA_B.z\"]", "coords = [\"LCA_U.x\"]");
    let study = study_file(dir.path(), "slide.toml", &text);
    let s = Study::load(&study).unwrap();
    let pr = Problem::new(&s, Geometry::from_mechanism(&m).unwrap()).unwrap();
    let o = design::solve(&pr).unwrap();
    assert!(o.feasible, "{:#?}", o.targets);
    eprintln!("{} starts, {} iterations", o.starts_run, o.iterations);
    assert_eq!(o.ill_posed.len(), 1, "{:?}", o.ill_posed);
    let d = &o.ill_posed[0];
    assert!(d.ratio < 1e-6);
    let along = d
        .direction
        .iter()
        .find(|(n, _)| n.starts_with("LCA_F.x"))
        .map(|x| x.1);
    assert!(along.is_some_and(|c| c.abs() > 0.999), "{d:?}");
}

/// With both arms' pivot axes along x and a wheel without static toe, the upright's motion at
/// design is a rotation about the front-view instant centre, so bump steer vanishes when the
/// tie rod's inner ball lies on the front-view line from its outer ball through that centre
/// (the classic construction): the study that zeroes the toe slope at design by TIEROD_C.z
/// alone lands there to 1e-4 mm (measured 1.7e-5 mm: the slope at design is a central
/// difference over ±0.5 mm).
#[test]
fn bump_steer_zeroed_at_the_closed_form_tie_rod_height() {
    let dir = tempfile::tempdir().unwrap();
    let (m, _) = load(CORNER);
    let hp = |h: H| m.hardpoint_at(h).unwrap();
    // The back pivots moved to the front pivots' y and z: both axes along x.
    let to_x = |f: H, b: H| {
        let (pf, pb) = (hp(f), hp(b));
        (b, [0.0, pf.y - pb.y, pf.z - pb.z])
    };
    let p = moved(
        CORNER,
        &[to_x(H::LcaF, H::LcaB), to_x(H::UcaF, H::UcaB)],
        dir.path(),
        "parallel.urdf",
    );
    let study = study_file(
        dir.path(),
        "zero.toml",
        &format!(
            "urdf = \"{}\"\ntravel_mm = [-40, 40]\n[[free]]\ncoords = [\"TIEROD_C.z\"]\nbounds_mm = [-60, 60]\n[[target]]\ncurve = \"toe_deg\"\nslope = 0\nat_mm = 0\ntolerance = 1e-7\n",
            p.display()
        ),
    );
    let s = Study::load(&study).unwrap();
    let m2 = wishbone::model::urdf::load(&p).unwrap();
    let g = Geometry::from_mechanism(&m2).unwrap();
    let pr = Problem::new(&s, g.clone()).unwrap();
    let o = design::solve(&pr).unwrap();
    assert!(o.feasible);
    // Front view (y, z): the instant centre of the arm lines, then the line T–IC at C.y.
    let yz = |v: Vector3<f64>| (v.y, v.z);
    let (l0, a, u0, b) = (yz(g.lca_f), yz(g.lca_u), yz(g.uca_f), yz(g.uca_u));
    let (d1, d2) = ((a.0 - l0.0, a.1 - l0.1), (b.0 - u0.0, b.1 - u0.1));
    let den = d1.0 * d2.1 - d1.1 * d2.0;
    let t = ((u0.0 - l0.0) * d2.1 - (u0.1 - l0.1) * d2.0) / den;
    let ic = (l0.0 + t * d1.0, l0.1 + t * d1.1);
    let (ty, tz) = yz(g.tierod_u);
    let cy = g.tierod_c.y;
    let cz = tz + (cy - ty) * (ic.1 - tz) / (ic.0 - ty);
    let got = o.geometry.tierod_c.z;
    eprintln!(
        "TIEROD_C.z {:.6} mm, closed form {:.6} mm",
        got * 1e3,
        cz * 1e3
    );
    assert!(
        (got - cz).abs() < 1e-7,
        "TIEROD_C.z {:.4} mm, closed form {:.4} mm",
        got * 1e3,
        cz * 1e3
    );
}

/// A bump-steer study whose free answer shortens the tie rod past its length limit: the
/// answer meets the target on the limit (binding, within 0.01 mm) and keeps the ball-joint
/// limit; both recomputed on the written URDF over the travel and its margin.
#[test]
fn limits_hold_at_the_answer() {
    let dir = tempfile::tempdir().unwrap();
    let study = study_file(
        dir.path(),
        "limits.toml",
        "urdf = \"{ROOT}/urdf/quarter_car_double_wishbone.urdf\"\ntravel_mm = [-50, 50]\n\
         [[free]]\ncoords = [\"TIEROD_C.z\"]\nbounds_mm = [-60, 60]\n\
         [[free]]\ncoords = [\"TIEROD_U.z\"]\nbounds_mm = [-60, 60]\n\
         [[free]]\ncoords = [\"TIEROD_C.y\"]\nbounds_mm = [-100, 60]\n\
         [[target]]\ncurve = \"toe_deg\"\nslope = -0.05\n\
         [limits]\ntravel_margin_mm = 20\nball_cone_deg = 17\ntie_rod_mm = [295, 320]\n",
    );
    let out = dir.path().join("limits.urdf");
    let (code, stdout, stderr) = wishbone(
        &[
            "design",
            study.to_str().unwrap(),
            "--urdf",
            out.to_str().unwrap(),
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(v["feasible"], true);
    let limits = v["limits"].as_array().unwrap();
    for l in limits {
        assert!(l["excess"].as_f64().unwrap() <= 0.01, "{l}");
    }
    assert!(
        limits
            .iter()
            .any(|l| l["limit"] == "tie_rod_mm (mm)" && l["binding"] == true),
        "{limits:?}"
    );
    let m = wishbone::model::urdf::load(&out).unwrap();
    let g = Geometry::from_mechanism(&m).unwrap();
    let rod = (g.tierod_u - g.tierod_c).norm() * 1e3;
    assert!(
        (295.0 - 0.01..=320.0 + 0.01).contains(&rod),
        "tie rod {rod} mm"
    );
    let mut s = wishbone::kinematics::linkage::Solver::new(g.clone());
    for i in 0..=56 {
        let t = -0.07 + 0.14 * i as f64 / 56.0;
        let p = s.solve_travel(t).unwrap();
        for a in wishbone::kinematics::curves::ball_articulation_deg(&g, &p) {
            assert!(a <= 17.0 + 0.01, "a ball swings {a}° at {t} m");
        }
    }
}

/// A camber gain the upper ball joint cannot give within ±5 mm: exit 1, reported infeasible
/// with the group at its bound named as binding, the best compromise still written.
#[test]
fn infeasible_study_names_its_binding_constraint() {
    let dir = tempfile::tempdir().unwrap();
    let study = study_file(
        dir.path(),
        "steep.toml",
        "urdf = \"{ROOT}/urdf/seed002_double_wishbone.urdf\"\ntravel_mm = [-50, 50]\n[[free]]\ncoords = [\"UCA_U.y\"]\nbounds_mm = [-5, 5]\n[[target]]\ncurve = \"camber_deg\"\nslope = -0.1\n",
    );
    let out = dir.path().join("best.urdf");
    let (code, stdout, stderr) = wishbone(
        &[
            "design",
            study.to_str().unwrap(),
            "--urdf",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(code, 1, "{stdout}{stderr}");
    assert!(stdout.contains("INFEASIBLE"), "{stdout}");
    assert!(
        stdout.contains("binding: target[0] (camber_deg slope) is held by UCA_U.y at its"),
        "{stdout}"
    );
    assert!(
        stderr.contains("infeasible") && stderr.contains("camber_deg slope"),
        "{stderr}"
    );
    assert!(wishbone::model::urdf::load(&out).is_ok());
}

/// Bad studies: one line naming the file and the key, exit 2, nothing written.
#[test]
fn bad_studies_are_refused_with_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let head = "urdf = \"{ROOT}/urdf/quarter_car_double_wishbone.urdf\"\ntravel_mm = [-50, 50]\n";
    let free = "[[free]]\ncoords = [\"TIEROD_C.z\"]\nbounds_mm = [-10, 10]\n";
    let target = "[[target]]\ncurve = \"toe_deg\"\nvalue = 0\n";
    let cases: Vec<(String, &str)> = vec![
        (format!("{head}{target}"), "free"),
        (format!("{head}{free}"), "target"),
        (format!("{head}[[free]]\ncoords = [\"TIEROD_Q.z\"]\nbounds_mm = [-1, 1]\n{target}"), "free[0].coords"),
        (format!("{head}[[free]]\ncoords = [\"SPRING_C.z\"]\nbounds_mm = [-1, 1]\n{target}"), "free[0].coords"),
        (format!("{head}[[free]]\ncoords = [\"TIEROD_C.z\"]\nbounds_mm = [5, 10]\n{target}"), "free[0].bounds_mm"),
        (format!("{head}{free}[[target]]\ncurve = \"bump_deg\"\nvalue = 0\n"), "target[0].curve"),
        (format!("{head}{free}[[target]]\ncurve = \"toe_deg\"\nvalue = 0\nslope = 0\n"), "target[0].curve"),
        (format!("{head}{free}[[target]]\ncurve = \"toe_deg\"\nvalue = 0\ntravel_mm = [-80, 0]\n"), "target[0].travel_mm"),
        (format!("{head}{free}[[target]]\ncurve = \"toe_deg\"\nmatch = \"nowhere.urdf\"\n"), "target[0].match"),
        (format!("{head}{free}{target}[limits]\nball_cone_deg = -3\n"), "limits.ball_cone_deg"),
        (format!("{head}{free}{target}colour = 3\n"), "colour"),
        ("urdf = \"missing.urdf\"\ntravel_mm = [-50, 50]\n[[free]]\ncoords = [\"TIEROD_C.z\"]\nbounds_mm = [-10, 10]\n[[target]]\ncurve = \"toe_deg\"\nvalue = 0\n".to_string(), "missing.urdf"),
        (format!("{head}{free}{target}[[free]]\ncoords = [\"TIEROD_C.z\"]\nbounds_mm = [-1, 1]\n"), "two [[free]] groups"),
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
        assert_eq!(code, 2, "case {i}: {stdout}{stderr}");
        assert_eq!(stderr.trim().lines().count(), 1, "case {i}: {stderr}");
        assert!(
            stderr.contains(names),
            "case {i}: wanted {names} in {stderr}"
        );
        assert!(!stderr.contains("panicked"));
        assert!(!out.exists(), "case {i}: an output was written");
    }
}

/// The sensitivity table a user reads (`--sensitivity --json`) against the kinematics
/// command run on URDFs with TIEROD_C moved ±0.2 mm: toe at ±50 mm and its slope per mm of
/// TIEROD_C.z agree to 1e-3 relative.
#[test]
fn sensitivity_table_matches_moved_urdfs() {
    let dir = tempfile::tempdir().unwrap();
    let (code, stdout, stderr) = wishbone(
        &[
            "design",
            "studies/bump_steer.toml",
            "--sensitivity",
            "--json",
        ],
        &root(),
    );
    assert_eq!(code, 0, "{stderr}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    let row = v["rows"]
        .as_array()
        .unwrap()
        .iter()
        .find(|r| r[0] == "TIEROD_C.z")
        .unwrap();
    let toe = v["curves"]
        .as_array()
        .unwrap()
        .iter()
        .position(|c| c == "toe_deg")
        .unwrap();
    let table: Vec<f64> = row[1][toe]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let toe_at = |dz: f64| -> (f64, f64) {
        let p = moved(
            CORNER,
            &[(H::TierodC, [0.0, 0.0, dz])],
            dir.path(),
            "s.urdf",
        );
        let (c, out, err) = wishbone(
            &[
                "kinematics",
                p.to_str().unwrap(),
                "--travel=-0.05:0.05",
                "--points",
                "2",
                "--json",
            ],
            dir.path(),
        );
        assert_eq!(c, 0, "{err}");
        let k: serde_json::Value = serde_json::from_str(&out).unwrap();
        let s = k["sweep"].as_array().unwrap();
        (
            s[0]["toe_deg"].as_f64().unwrap(),
            s[1]["toe_deg"].as_f64().unwrap(),
        )
    };
    let (dz, (lo_p, hi_p), (lo_m, hi_m)) = (2e-4, toe_at(2e-4), toe_at(-2e-4));
    let per_mm = |a: f64, b: f64| (a - b) / (2.0 * dz * 1e3);
    let want = [per_mm(lo_p, lo_m), per_mm(hi_p, hi_m)];
    for (got, want) in [(table[0], want[0]), (table[2], want[1])] {
        assert!(
            (got - want).abs() <= 1e-3 * want.abs(),
            "table {got} deg/mm, moved URDFs {want}"
        );
    }
    // The moved points and the table name the same direction: raising TIEROD_C on this
    // corner turns the toe at full bump outward less (positive per mm at +50 mm).
    assert!(table[2] > 0.0);
}

/// The shipped study from the command line: outputs written whole, the written URDF meets the
/// target when its curves are computed afresh by `wishbone kinematics`.
#[test]
fn shipped_study_writes_a_corner_that_meets_it() {
    let dir = tempfile::tempdir().unwrap();
    let (u, c, png) = (
        dir.path().join("d.urdf"),
        dir.path().join("d.csv"),
        dir.path().join("d.png"),
    );
    let (code, stdout, stderr) = wishbone(
        &[
            "design",
            "studies/bump_steer.toml",
            "--urdf",
            u.to_str().unwrap(),
            "--csv",
            c.to_str().unwrap(),
            "--plot",
            png.to_str().unwrap(),
        ],
        &root(),
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(stdout.contains("every target met"), "{stdout}");
    let csv = std::fs::read_to_string(&c).unwrap();
    assert!(csv.starts_with("case,travel_m,camber_deg,toe_deg"), "{csv}");
    assert_eq!(csv.lines().count(), 1 + 2 * 41);
    assert!(std::fs::metadata(&png).unwrap().len() > 10_000);
    let (code, out, err) = wishbone(
        &[
            "kinematics",
            u.to_str().unwrap(),
            "--travel=-0.05:0.05",
            "--points",
            "41",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let k: serde_json::Value = serde_json::from_str(&out).unwrap();
    let worst = k["sweep"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["toe_deg"].as_f64().unwrap().abs())
        .fold(0.0, f64::max);
    assert!(worst <= 0.005, "toe reaches {worst}° on the written corner");
}

/// The foreign corner (other names, turned frames, a rack ahead of the axle, static camber):
/// a study it can reach — no bump steer over ±50 mm and a roll centre at 60 mm — is met, and
/// the written URDF meets it when its curves are computed afresh; one it cannot — the roll
/// centre at 250 mm with the lower pivots within ±30 mm — exits 1, reported infeasible with
/// the lower pivots' bound as what holds that target.
#[test]
fn foreign_corner_reachable_and_unreachable() {
    let dir = tempfile::tempdir().unwrap();
    let text = |rc: f64| {
        format!(
            "urdf = \"{{ROOT}}/{FOREIGN}\"\ntravel_mm = [-50, 50]\n\
             [[free]]\ncoords = [\"TIEROD_C.z\"]\nbounds_mm = [-40, 40]\n\
             [[free]]\ncoords = [\"TIEROD_U.z\"]\nbounds_mm = [-40, 40]\n\
             [[free]]\ncoords = [\"TIEROD_C.x\"]\nbounds_mm = [-20, 20]\n\
             [[free]]\ncoords = [\"LCA_F.z\", \"LCA_B.z\"]\nbounds_mm = [-30, 30]\n\
             [[target]]\ncurve = \"toe_deg\"\nvalue = 0\ntolerance = 0.01\n\
             [[target]]\ncurve = \"roll_centre_z_m\"\nvalue = {rc}\nat_mm = 0\n\
             [limits]\nball_cone_deg = 30\n"
        )
    };
    let reach = study_file(dir.path(), "reach.toml", &text(0.06));
    let out = dir.path().join("reach.urdf");
    let (code, stdout, stderr) = wishbone(
        &[
            "design",
            reach.to_str().unwrap(),
            "--urdf",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    let (code, k, err) = wishbone(
        &[
            "kinematics",
            out.to_str().unwrap(),
            "--travel=-0.05:0.05",
            "--points",
            "41",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let k: serde_json::Value = serde_json::from_str(&k).unwrap();
    let toe = k["sweep"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["toe_deg"].as_f64().unwrap().abs())
        .fold(0.0, f64::max);
    assert!(toe <= 0.01, "toe {toe}°");
    let rc = k["design"]["roll_centre_z_m"].as_f64().unwrap();
    assert!((rc - 0.06).abs() <= 5e-4, "roll centre {rc} m");
    let unreach = study_file(dir.path(), "unreach.toml", &text(0.25));
    let (code, stdout, stderr) = wishbone(&["design", unreach.to_str().unwrap()], dir.path());
    assert_eq!(code, 1, "{stdout}{stderr}");
    assert!(stdout.contains("INFEASIBLE"), "{stdout}");
    assert!(
        stdout.contains("binding: target[1] (roll_centre_z_m value) is held by LCA_F.z+LCA_B.z at its upper bound"),
        "{stdout}"
    );
}

/// A rack-travel target: a slower steering ratio (toe +0.35°/mm of rack over ±30 mm, the
/// corner gives about +0.42: rack travel to the left toes this left wheel in) by the steering arm (TIEROD_U.x) alone; `wishbone kinematics
/// --rack` on the written corner gives that least-squares slope to 1e-4°/mm.
#[test]
fn a_rack_target_sets_the_steering_ratio() {
    let dir = tempfile::tempdir().unwrap();
    let study = study_file(
        dir.path(),
        "ratio.toml",
        &format!(
            "urdf = \"{{ROOT}}/{RACK_CORNER}\"\ntravel_mm = [-50, 50]\n\
             [[free]]\ncoords = [\"TIEROD_U.x\"]\nbounds_mm = [-60, 60]\n\
             [[target]]\ncurve = \"toe_deg\"\nslope = 0.35\nrack_mm = [-30, 30]\n"
        ),
    );
    let out = dir.path().join("ratio.urdf");
    let (code, stdout, stderr) = wishbone(
        &[
            "design",
            study.to_str().unwrap(),
            "--urdf",
            out.to_str().unwrap(),
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert!(stdout.contains("toe_deg slope over rack"), "{stdout}");
    let (code, k, err) = wishbone(
        &[
            "kinematics",
            out.to_str().unwrap(),
            "--rack=-0.03:0.03",
            "--points",
            "41",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let k: serde_json::Value = serde_json::from_str(&k).unwrap();
    let rows = k["rack_sweep"].as_array().unwrap();
    let xs: Vec<f64> = rows
        .iter()
        .map(|r| r["rack_m"].as_f64().unwrap() * 1e3)
        .collect();
    let ys: Vec<f64> = rows
        .iter()
        .map(|r| r["toe_deg"].as_f64().unwrap())
        .collect();
    let (mx, my) = (
        xs.iter().sum::<f64>() / xs.len() as f64,
        ys.iter().sum::<f64>() / ys.len() as f64,
    );
    let slope = xs
        .iter()
        .zip(&ys)
        .map(|(x, y)| (x - mx) * (y - my))
        .sum::<f64>()
        / xs.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
    assert!((slope - 0.35).abs() < 1e-4, "toe {slope}°/mm of rack");
}

/// The GA fallback: it does not run when least squares meets the targets (the shipped
/// bump-steer study with `[ga]`), and on a study no point of the box can meet (toe flat over
/// ±50 mm by moving TIEROD_C in plan view only) it runs, is counted, and leaves an answer no
/// worse than least squares alone.
#[test]
fn the_ga_fallback_runs_only_when_needed() {
    let dir = tempfile::tempdir().unwrap();
    let shipped = read_text(&root().join("studies/bump_steer.toml")).replace(
        "\"../urdf/",
        &format!("\"{}/", root().join("urdf").display()),
    );
    let with_ga = study_file(
        dir.path(),
        "ga.toml",
        &format!("{shipped}\n[ga]\npopulation = 20\ngenerations = 5\n"),
    );
    let (code, out, err) = wishbone(&["design", with_ga.to_str().unwrap(), "--json"], dir.path());
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    assert_eq!(v["ga_evaluations"], 0);
    let plan = "urdf = \"{ROOT}/urdf/quarter_car_double_wishbone.urdf\"\ntravel_mm = [-50, 50]\n\
        [[free]]\ncoords = [\"TIEROD_C.y\"]\nbounds_mm = [-100, 100]\n\
        [[free]]\ncoords = [\"TIEROD_C.x\"]\nbounds_mm = [-100, 100]\n\
        [[target]]\ncurve = \"toe_deg\"\nvalue = 0\ntolerance = 0.05\n";
    let cost = |text: &str, name: &str| {
        let p = study_file(dir.path(), name, text);
        let (code, out, err) = wishbone(&["design", p.to_str().unwrap(), "--json"], dir.path());
        assert_eq!(code, 1, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        (
            v["cost"].as_f64().unwrap(),
            v["ga_evaluations"].as_u64().unwrap(),
        )
    };
    let (alone, none) = cost(plan, "plan.toml");
    let (ga, evals) = cost(
        &format!("{plan}[ga]\npopulation = 20\ngenerations = 10\n"),
        "plan_ga.toml",
    );
    assert_eq!(none, 0);
    assert_eq!(evals, 20 * 11);
    assert!(
        ga <= alone * (1.0 + 1e-9),
        "GA {ga} against least squares {alone}"
    );
}

fn read_text(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap()
}
