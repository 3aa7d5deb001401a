//! URDF input as a user meets it: ROS check_urdf accepts our files, and every structural error
//! gets one line naming the file, line and element, with exit code 2 — including those that
//! check_urdf lets through.

mod common;
use common::*;

use std::path::Path;
use std::process::Command;

fn good() -> String {
    std::fs::read_to_string(root().join("urdf/quarter_car_double_wishbone.urdf")).unwrap()
}

fn check(dir: &Path, text: &str) -> (i32, String) {
    let p = dir.join("bad.urdf");
    std::fs::write(&p, text).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_wishbone"))
        .args(["check", p.to_str().unwrap()])
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn rejects(text: &str, needles: &[&str]) {
    let dir = tempfile::tempdir().unwrap();
    let (code, err) = check(dir.path(), text);
    assert_eq!(code, 2, "{needles:?}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.contains("bad.urdf"), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "'{n}' missing from: {err}");
    }
}

#[test]
fn ros_check_urdf_accepts_our_files() {
    let Some(tool) = check_urdf() else { return };
    for f in [
        "urdf/quarter_car_double_wishbone.urdf",
        "urdf/seed002_double_wishbone.urdf",
        "urdf/corner_separate_damper.urdf",
        "urdf/quarter_car_bushed.urdf",
    ] {
        let out = Command::new(tool).arg(root().join(f)).output().unwrap();
        let text = String::from_utf8_lossy(&out.stdout);
        assert!(out.status.success(), "{f}: {text}");
        assert!(text.contains("Successfully Parsed XML"), "{text}");
        // A corner is written from its chassis; the loader adds the rig.
        assert!(text.contains("root Link: chassis"), "{text}");
    }
}

/// The shipped corner with the rig written into the file (a ground and a slide at zero), as
/// the loader adds it under a corner written from its chassis.
fn with_rig_written(text: &str) -> String {
    text.replacen(
        "  <link name=\"chassis\">",
        "  <link name=\"ground\"/>\n  <joint name=\"rig\" type=\"prismatic\">\n    <parent link=\"ground\"/>\n    <child link=\"chassis\"/>\n    <origin xyz=\"0 0 0\"/>\n    <axis xyz=\"0 0 1\"/>\n    <limit lower=\"-0.5\" upper=\"0.5\" effort=\"100000\" velocity=\"100\"/>\n  </joint>\n  <link name=\"chassis\">",
        1,
    )
}

#[test]
fn a_corner_needs_no_rig_of_its_own() {
    // The shipped corner has none: the loader's rig and one written out give the same run,
    // byte for byte, over a bump that moves every joint.
    let dir = tempfile::tempdir().unwrap();
    let text = good();
    assert!(
        !text.contains("name=\"rig\""),
        "the shipped corner writes no rig"
    );
    std::fs::write(dir.path().join("bare.urdf"), &text).unwrap();
    std::fs::write(dir.path().join("rigged.urdf"), with_rig_written(&text)).unwrap();
    let mut csv = Vec::new();
    for name in ["bare", "rigged"] {
        let scene = dir.path().join(format!("{name}.toml"));
        std::fs::write(
            &scene,
            format!("[model]\ntype = \"multibody\"\nurdf = \"{name}.urdf\"\n[sim]\nduration_s = 0.6\ndt_s = 0.001\n[road]\ntype = \"step\"\nheight_m = 0.02\nat_s = 0.1\n[[case]]\nname = \"passive\"\n"),
        )
        .unwrap();
        let out_csv = format!("{name}.csv");
        let (code, _, err) = wishbone(
            &["simulate", &format!("{name}.toml"), "--csv", &out_csv],
            dir.path(),
        );
        assert_eq!(code, 0, "{err}");
        csv.push(std::fs::read_to_string(dir.path().join(&out_csv)).unwrap());
    }
    assert!(csv[0].lines().count() > 500, "{}", csv[0].len());
    assert_eq!(
        csv[0], csv[1],
        "the loader's rig differs from the rig written out"
    );
    // `check` lists the file's links and names the loader's rig apart.
    let (code, out, err) = wishbone(&["check", "bare.urdf"], dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("6 links (chassis, lower_arm, upper_arm, upright, wheel, tie_rod), 5 joints, on the loader's rig"),
        "{out}"
    );
    let (code, out, err) = wishbone(&["check", "rigged.urdf"], dir.path());
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("7 links (ground, chassis,"), "{out}");
    assert!(out.contains("6 joints, 2 loop closures"), "{out}");
    // The names are the loader's there; and the root's mass must be physical.
    rejects(
        &text
            .replacen("<link name=\"tie_rod\">", "<link name=\"ground\">", 1)
            .replace("link=\"tie_rod\"", "link=\"ground\""),
        &["<link name=\"ground\">", "rename it"],
    );
    rejects(
        &text.replacen("<mass value=\"350\"/>", "<mass value=\"-350\"/>", 1),
        &["<link name=\"chassis\">", "not physical"],
    );
}

#[test]
fn a_second_parent_is_refused_though_check_urdf_accepts_it() {
    // The tie rod gets a second parent: check_urdf parses this, we must not.
    let text = good().replace(
        "  <!-- Wishbone extension",
        "  <joint name=\"second\" type=\"fixed\"><parent link=\"upright\"/><child link=\"tie_rod\"/></joint>\n  <!-- Wishbone extension",
    );
    if let Some(tool) = check_urdf() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("two_parents.urdf");
        std::fs::write(&p, &text).unwrap();
        let ok = Command::new(tool)
            .arg(&p)
            .output()
            .unwrap()
            .status
            .success();
        eprintln!(
            "check_urdf on a link with two parents: {}",
            if ok { "accepted" } else { "rejected" }
        );
    }
    rejects(&text, &["<joint name=\"second\">", "already has a parent"]);
}

#[test]
fn structural_errors_name_the_element() {
    let g = good();
    rejects(
        &g.replace("<child link=\"upright\"/>", "<child link=\"uprite\"/>"),
        &[
            "<joint name=\"lower_ball\">",
            "child link 'uprite' does not exist",
        ],
    );
    rejects(
        &g.replace(
            "<parent link=\"chassis\"/>\n    <child link=\"upper_arm\"/>",
            "<parent link=\"chasis\"/>\n    <child link=\"upper_arm\"/>",
        ),
        &["<joint name=\"upper_pivot\">", "parent link 'chasis'"],
    );
    rejects(
        &g.replace("<link name=\"tie_rod\">", "<link name=\"wheel\">"),
        &["a second link named 'wheel'"],
    );
    rejects(
        &g.replace("<joint name=\"spindle\"", "<joint name=\"lower_ball\""),
        &["a second joint named 'lower_ball'"],
    );
    rejects(
        &g.replace("<mass value=\"4.0\"/>", "<mass value=\"-4.0\"/>"),
        &["<link name=\"lower_arm\">", "not physical"],
    );
    rejects(
        &g.replace("<mass value=\"4.0\"/>", "<mass value=\"nan\"/>"),
        &["<link name=\"lower_arm\">", "finite"],
    );
    rejects(
        &g.replace(
            "ixx=\"0.05\" ixy=\"0\" ixz=\"0\" iyy=\"0.03\"",
            "ixx=\"0.05\" ixy=\"0.2\" ixz=\"0\" iyy=\"0.03\"",
        ),
        &["<link name=\"lower_arm\">", "positive definite"],
    );
    rejects(
        &g.replace("izz=\"0.075\"", "izz=\"0.5\""),
        &["<link name=\"lower_arm\">", "triangle inequality"],
    );
    rejects(
        &g.replace(
            "<axis xyz=\"0.996889572558454 -0.074766717941884 -0.024922239313961\"/>",
            "<axis xyz=\"0 0 0\"/>",
        ),
        &["<joint name=\"lower_pivot\">", "axis is zero"],
    );
    rejects(
        &g.replacen("type=\"revolute\"", "type=\"planar\"", 1),
        &["<joint name=\"lower_pivot\">", "not supported"],
    );
    rejects(
        &g.replace("<wb:ball joint=\"lower_ball\"/>", ""),
        &["<joint name=\"lower_ball\">", "<wb:ball"],
    );
}

/// A corner's chassis (the root, with a mass) is held to the inertia checks of every other
/// link with a mass (issue 36: principal moments 10, 1, 1 kg·m² passed `check` with exit 0);
/// a massless root, the fixed ground, carries no inertia to check.
#[test]
fn the_chassis_inertia_is_checked_like_every_link_with_a_mass() {
    let g = good();
    let chassis = "ixx=\"50\" ixy=\"0\" ixz=\"0\" iyy=\"50\" iyz=\"0\" izz=\"50\"";
    assert!(
        g.contains(chassis),
        "the shipped corner's chassis inertia moved"
    );
    rejects(
        &g.replace(
            chassis,
            "ixx=\"10\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"",
        ),
        &["<link name=\"chassis\">", "triangle inequality"],
    );
    rejects(
        &g.replace(
            chassis,
            "ixx=\"50\" ixy=\"80\" ixz=\"0\" iyy=\"50\" iyz=\"0\" izz=\"50\"",
        ),
        &["<link name=\"chassis\">", "positive definite"],
    );
    rejects(
        &g.replace(
            chassis,
            "ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"",
        ),
        &["<link name=\"chassis\">", "positive definite"],
    );
    // The ground of a corner on its own rig: no mass, an inertia given or not, passes.
    let dir = tempfile::tempdir().unwrap();
    let rigged = with_rig_written(&g).replace(
        "<link name=\"ground\"/>",
        "<link name=\"ground\"><inertial><mass value=\"0\"/>\
         <inertia ixx=\"10\" ixy=\"0\" ixz=\"0\" iyy=\"1\" iyz=\"0\" izz=\"1\"/></inertial></link>",
    );
    let (code, err) = check(dir.path(), &rigged);
    assert_eq!(code, 0, "{err}");
}

#[test]
fn extension_errors_name_the_element() {
    let g = good();
    rejects(
        &g.replace(
            "link1=\"upper_arm\" link2=\"upright\"",
            "link1=\"upper_arm\" link2=\"knuckle\"",
        ),
        &[
            "<wb:loop name=\"upper_ball\">",
            "'knuckle' that does not exist",
        ],
    );
    rejects(
        &g.replace("<wb:tire link=\"wheel\"", "<wb:tire link=\"rim\""),
        &["<wb:tire link=\"rim\">", "does not exist"],
    );
    rejects(
        &g.replace("stiffness=\"200000\"", "stiffness=\"-1\""),
        &["<wb:tire", "not physical"],
    );
    rejects(
        &g.replace(
            "<wb:hardpoint name=\"UCA_U\" xyz=\"-0.02 0.68 0.52\"/>",
            "<wb:hardpoint name=\"UCA_U\" xyz=\"-0.02 0.68 0.53\"/>",
        ),
        &[
            "<wb:hardpoint name=\"UCA_U\">",
            "not at any joint or loop closure",
        ],
    );
    rejects(&g.replace("<wb:loop name=\"upper_ball\" link1=\"upper_arm\" link2=\"upright\" xyz=\"-0.02 0.68 0.52\"/>", "<wb:loop name=\"upper_ball\" link1=\"upper_arm\" link2=\"upright\" xyz1=\"-0.14 0.23 0.02\" xyz2=\"-0.02 -0.04 0.39\"/>"), &["<wb:loop name=\"upper_ball\">", "apart at the design position"]);
    rejects(
        &g.replace(
            "<wb:ball joint=\"tierod_inner\"/>",
            "<wb:ball joint=\"tierod_inner\"/>\n  <wb:bushings joint=\"x\"/>",
        ),
        &["unknown extension element wb:bushings"],
    );
    rejects(
        &g.replace("wheel_rate=\"20000\"", "wheel_rat=\"20000\""),
        &[
            "<wb:coilover name=\"coilover\">",
            "unknown attribute 'wheel_rat'",
        ],
    );
}

#[test]
fn malformed_truncated_and_entity_files() {
    let g = good();
    rejects(&g[..g.len() / 2], &["malformed XML"]);
    rejects(
        "<robot name=\"x\"><link name=\"a\"></robot>",
        &["bad.urdf:1", "malformed XML"],
    );
    let bomb = "<?xml version=\"1.0\"?>\n<!DOCTYPE r [<!ENTITY a \"aaaaaaaaaa\"><!ENTITY b \"&a;&a;&a;&a;&a;\">]>\n<robot name=\"&b;\"><link name=\"a\"/></robot>\n";
    rejects(bomb, &["DTDs and entities are not allowed"]);
    rejects("<model name=\"x\"/>", &["<model>", "must be <robot>"]);
    let dir = tempfile::tempdir().unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_wishbone"))
        .args(["check", dir.path().join("none.urdf").to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn check_prints_a_summary() {
    let out = Command::new(env!("CARGO_BIN_EXE_wishbone"))
        .args([
            "check",
            root()
                .join("urdf/quarter_car_double_wishbone.urdf")
                .to_str()
                .unwrap(),
        ])
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(
        text.contains("6 links") && text.contains("2 loop closures") && text.contains("4 DoF"),
        "{text}"
    );
}

#[test]
fn kinematics_command_and_its_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let u = root().join("urdf/quarter_car_double_wishbone.urdf");
    let out = Command::new(env!("CARGO_BIN_EXE_wishbone"))
        .args([
            "kinematics",
            u.to_str().unwrap(),
            "--travel=-0.08:0.08",
            "--csv",
            "k.csv",
            "--plot",
            "k.png",
            "--json",
        ])
        .current_dir(dir.path())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let d = &v["design"];
    // Design values of our hardpoints, computed by hand from the URDF.
    let kpi = (0.04f64).atan2(0.38).to_degrees();
    let caster = (0.02f64).atan2(0.38).to_degrees();
    assert!((d["kpi_deg"].as_f64().unwrap() - kpi).abs() < 1e-6, "{d}");
    assert!(
        (d["caster_deg"].as_f64().unwrap() - caster).abs() < 1e-6,
        "{d}"
    );
    assert!(d["camber_deg"].as_f64().unwrap().abs() < 1e-6);
    assert_eq!(v["sweep"].as_array().unwrap().len(), 33);
    let bad = Command::new(env!("CARGO_BIN_EXE_wishbone"))
        .args(["kinematics", u.to_str().unwrap(), "--travel", "0.1:-0.1"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--travel"));
    // A count of points beyond the sweep's bound is refused at once, in one line (10**9
    // aborted on its allocation, exit 134; a million ran for half a minute).
    for (n, rack) in [
        ("1000000000", false),
        ("10002", false),
        ("1", false),
        ("1000000000", true),
    ] {
        let urdf = if rack {
            root().join("urdf/corner_separate_damper.urdf")
        } else {
            u.clone()
        };
        let mut args = vec![
            "kinematics".to_string(),
            urdf.display().to_string(),
            "--points".into(),
            n.into(),
        ];
        if rack {
            args.push("--rack=-0.03:0.03".into());
        }
        let t0 = std::time::Instant::now();
        let bad = Command::new(env!("CARGO_BIN_EXE_wishbone"))
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&bad.stderr);
        assert_eq!(bad.status.code(), Some(2), "{args:?}: {err}");
        assert!(t0.elapsed().as_secs_f64() < 1.0, "{args:?}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(
            err.contains("--points") && err.contains("between 2 and 10001"),
            "{err}"
        );
    }
}

/// The real corner's elements: bad tables, missing links, a stop with no clearance left.
#[test]
fn force_element_errors_name_the_element() {
    let real = std::fs::read_to_string(root().join("urdf/corner_separate_damper.urdf")).unwrap();
    let stop = "table=\"0 0, 0.005 400, 0.01 1500, 0.02 7000, 0.03 20000\"";
    assert!(real.contains(stop));
    for (bad, needles) in [
        (
            real.replace(stop, "table=\"0 0, 0.01 1500, 0.005 400\""),
            vec![
                "<wb:bumpstop name=\"bumpstop\">",
                "table: x must increase: point 3",
            ],
        ),
        (
            real.replace(stop, "table=\"0 0, 0.01 1500, 0.02 400\""),
            vec!["wb:bumpstop", "F must not decrease: point 3"],
        ),
        (
            real.replace(stop, "table=\"0 0\""),
            vec!["wb:bumpstop", "needs at least two points"],
        ),
        (
            real.replace(stop, "table=\"0 0, 0.01 inf\""),
            vec!["wb:bumpstop", "point 2", "not two finite numbers"],
        ),
        (
            real.replace("clearance=\"0.03\"", "clearance=\"0\""),
            vec!["wb:bumpstop", "clearance used up"],
        ),
        (
            real.replace(
                "<wb:damper name=\"damper\" link1=\"chassis\"",
                "<wb:damper name=\"damper\" link1=\"frame\"",
            ),
            vec![
                "<wb:damper name=\"damper\">",
                "link1 names a link 'frame' that does not exist",
            ],
        ),
        (
            real.replace("bump=\"3000\"", "bump=\"-3000\""),
            vec!["wb:damper", "bump = -3000 is not physical"],
        ),
        (
            real.replace("name=\"reboundstop\"", "name=\"bumpstop\""),
            vec!["a second force element named 'bumpstop'"],
        ),
        (
            real.replace(
                "<wb:hardpoint name=\"SHOCK_C\" xyz=\"-0.10 0.52 0.62\"/>",
                "<wb:hardpoint name=\"SHOCK_C\" xyz=\"0 0.55 0.60\"/>",
            ),
            vec!["SHOCK_C", "differs from the damper's end"],
        ),
    ] {
        rejects(&bad, &needles);
    }
}

/// Springs and the rack: bad laws, preloads, links and joints are one line naming the element.
#[test]
fn spring_and_rack_errors_name_the_element() {
    let real = std::fs::read_to_string(root().join("urdf/corner_separate_damper.urdf")).unwrap();
    let law = "stiffness=\"45000\" free_length=\"0.545\"";
    assert!(real.contains(law));
    let extra = "<wb:spring name=\"helper\" link1=\"chassis\" link2=\"lower_arm\" xyz1=\"0 0.55 0.60\" xyz2=\"0 0.60 0.17\" stiffness=\"5000\"/>";
    for (bad, needles) in [
        (
            real.replace(law, "stiffness=\"45000\" wheel_rate=\"20000\""),
            vec!["<wb:spring name=\"spring\">", "give one of stiffness"],
        ),
        (
            real.replace(
                law,
                "table=\"0 0, 0.1 5000, 0.2 4000\" free_length=\"0.545\"",
            ),
            vec!["wb:spring", "F must not decrease: point 3"],
        ),
        (
            real.replace(
                law,
                "table=\"0 0, 0.1 5000, 0.2 5000\" free_length=\"0.545\"",
            ),
            vec!["wb:spring", "a spring's force must rise"],
        ),
        (
            real.replace(law, "table=\"0.01 0, 0.1 5000\""),
            vec!["wb:spring", "starts at \"0 0\""],
        ),
        (
            real.replace(
                law,
                "stiffness=\"45000\" free_length=\"0.545\" preload=\"100\"",
            ),
            vec!["wb:spring", "free_length or preload, not both"],
        ),
        (
            real.replace(law, "stiffness=\"45000\" free_length=\"-0.5\""),
            vec!["wb:spring", "free_length = -0.5 is not physical"],
        ),
        (
            real.replace("<wb:actuator", &format!("{extra}<wb:actuator")),
            vec!["<wb:spring name=\"helper\">", "give this one free_length"],
        ),
        (
            real.replace(
                "<wb:rack joint=\"rack_slide\"/>",
                "<wb:rack joint=\"rack\"/>",
            ),
            vec![
                "<wb:rack joint=\"rack\">",
                "names a joint 'rack' that does not exist",
            ],
        ),
        (
            real.replace(
                "<wb:rack joint=\"rack_slide\"/>",
                "<wb:rack joint=\"lower_pivot\"/>",
            ),
            vec![
                "<wb:rack joint=\"lower_pivot\">",
                "must be a prismatic joint from the chassis",
            ],
        ),
    ] {
        rejects(&bad, &needles);
    }
}

/// One list of hardpoints: every name round-trips, the shipped corner gives each one the
/// linkage solves for, and the linkage's geometry reads and moves them by id.
#[test]
fn hardpoints_have_one_name_each() {
    use wishbone::model::mechanism::HardpointId;
    let names: Vec<&str> = HardpointId::ALL.iter().map(|h| h.name()).collect();
    let mut unique = names.clone();
    unique.sort();
    unique.dedup();
    assert_eq!(unique.len(), names.len(), "{names:?}");
    for h in HardpointId::ALL {
        assert_eq!(HardpointId::from_name(h.name()), Some(h));
    }
    assert_eq!(HardpointId::from_name("LCA_X"), None);
    let m =
        wishbone::model::urdf::load(&common::root().join("urdf/quarter_car_double_wishbone.urdf"))
            .unwrap();
    let mut g = wishbone::kinematics::linkage::Geometry::from_mechanism(&m).unwrap();
    for h in HardpointId::ALL {
        if let Some(p) = g.point(h) {
            assert_eq!(Some(p), m.hardpoint_at(h), "{h}");
        }
    }
    *g.point_mut(HardpointId::TierodC).unwrap() += nalgebra::Vector3::new(0.0, 0.0, 1e-3);
    assert!(
        (g.tierod_c.z - (m.hardpoint_at(HardpointId::TierodC).unwrap().z + 1e-3)).abs() < 1e-15
    );
    assert!(g.point(HardpointId::SpringC).is_none());
}

/// A bushing's bad data is one line naming the file and the bushing, exit 2: a zero, negative,
/// NaN or infinite rate, a table that does not rise, a joint that does not exist or the rig's.
#[test]
fn bushing_errors_name_the_element() {
    let base = std::fs::read_to_string(root().join("urdf/quarter_car_bushed.urdf")).unwrap();
    let front = r#"radial="5e6" axial="8e5" conical="1.7e4" torsional="60""#;
    let with = |attrs: &str| base.replacen(front, attrs, 1);
    assert!(base.contains(front));
    for (attrs, needles) in [
        (
            r#"radial="0" axial="8e5" conical="1.7e4""#,
            &["lca_front", "radial = 0 is not physical", "above zero"][..],
        ),
        (
            r#"radial="-5e6" axial="8e5" conical="1.7e4""#,
            &["lca_front", "radial = -5000000 is not physical"],
        ),
        (
            r#"radial="NaN" axial="8e5" conical="1.7e4""#,
            &["lca_front", "radial = NaN is not physical"],
        ),
        (
            r#"radial="inf" axial="8e5" conical="1.7e4""#,
            &["lca_front", "radial = inf is not physical"],
        ),
        (
            r#"radial="5e6" axial="8e5" conical="1.7e4" torsional="0""#,
            &["lca_front", "leave torsional out"],
        ),
        (
            r#"axial="8e5" conical="1.7e4""#,
            &["lca_front", "needs radial"],
        ),
        (
            r#"radial="5e6" radial_table="0 0, 1e-3 5e3" axial="8e5" conical="1.7e4""#,
            &["lca_front", "not both"],
        ),
        (
            r#"radial_table="0 0, 1e-3 5e3, 2e-3 4e3" axial="8e5" conical="1.7e4""#,
            &["lca_front", "radial_table", "F must not decrease"],
        ),
        (
            r#"radial_table="0 0, 1e-3 5e3, 2e-3 5e3" axial="8e5" conical="1.7e4""#,
            &["lca_front", "radial_table", "must rise with every point"],
        ),
        (
            r#"radial_table="1e-4 0, 1e-3 5e3" axial="8e5" conical="1.7e4""#,
            &["lca_front", "starts at \"0 0\""],
        ),
    ] {
        rejects(&with(attrs), needles);
    }
    for (from, to, needles) in [
        (
            r#"joint="lower_pivot" xyz="0.20 0.35 0.15""#,
            r#"joint="no_such_joint" xyz="0.20 0.35 0.15""#,
            &["lca_front", "no_such_joint", "does not exist"][..],
        ),
        (
            r#"joint="lower_pivot" xyz="0.20 0.35 0.15""#,
            r#"joint="rig""#,
            &["lca_front", "rig", "holds the chassis to the ground"],
        ),
        (
            r#"joint="lower_pivot" xyz="0.20 0.35 0.15""#,
            r#"joint="spindle""#,
            &["lca_front", "spin joint"],
        ),
        (
            r#"joint="lower_pivot" xyz="0.20 0.35 0.15""#,
            r#"joint="lower_pivot" xyz="0.20 0.45 0.15""#,
            &["lca_front", "off the axis"],
        ),
        (
            r#"joint="lower_pivot" xyz="0.20 0.35 0.15""#,
            r#"joint="lower_ball""#,
            &["lca_front", "needs axis"],
        ),
        (
            r#"radial_damping="1500""#,
            r#"radial_damping="-1""#,
            &["lca_front", "radial_damping = -1 is not physical"],
        ),
    ] {
        assert!(base.contains(from));
        rejects(&base.replacen(from, to, 1), needles);
    }
}
