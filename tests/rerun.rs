//! Recordings opened with the real rerun CLI of the same version (installed by scripts/test;
//! under CI its absence is a failure): the file verifies, and its entities and row counts are
//! those the run logged.

mod common;
use common::*;

use std::process::Command;

fn rerun() -> Option<&'static str> {
    let ok = Command::new("rerun")
        .arg("--version")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).contains(" 0.36."));
    if ok.unwrap_or(false) {
        return Some("rerun");
    }
    assert!(
        std::env::var("CI").is_err(),
        "the rerun 0.36 CLI is missing under CI: scripts/test installs rerun-sdk"
    );
    eprintln!("rerun 0.36 CLI not installed: skipped outside CI (run scripts/test)");
    None
}

fn verify(tool: &str, file: &std::path::Path) {
    let out = Command::new(tool)
        .args(["rrd", "verify", file.to_str().unwrap()])
        .output()
        .unwrap();
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    // `rrd verify` exits 0 even on garbage: read its words.
    assert!(
        out.status.success() && text.contains("1 file verified"),
        "{text}"
    );
}

/// `rerun rrd print -vvv`: every chunk with its rows.
fn print_rows(tool: &str, file: &std::path::Path) -> String {
    let out = Command::new(tool)
        .args(["rrd", "print", "-vvv", file.to_str().unwrap()])
        .output()
        .unwrap();
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The `[[x, y, z]]` cells of one printed row, in order.
fn triples(row: &str) -> Vec<[f64; 3]> {
    row.match_indices("[[")
        .map(|(j, _)| {
            let end = j + row[j..].find("]]").unwrap();
            let v: Vec<f64> = row[j + 2..end]
                .split(',')
                .map(|x| x.trim().parse().unwrap())
                .collect();
            [v[0], v[1], v[2]]
        })
        .collect()
}

/// Run wishbone with `args` in `dir`, send it Ctrl-C (SIGINT, by its process id) after `ms`
/// and return its stderr; it must exit 130.
fn interrupted(args: &[&str], dir: &std::path::Path, ms: u64) -> String {
    let child = Command::new(env!("CARGO_BIN_EXE_wishbone"))
        .args(args)
        .current_dir(dir)
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(std::time::Duration::from_millis(ms));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let out = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr).to_string();
    assert_eq!(out.status.code(), Some(130), "{err}");
    err
}

/// Rows an entity has across the chunks of `rerun rrd print` output.
fn chunk_rows(text: &str, entity: &str) -> usize {
    let tail = format!(" - {entity} - ");
    text.lines()
        .filter(|l| l.starts_with("Chunk(") && l.contains(&tail))
        .map(|l| {
            let a = l.find(" with ").unwrap() + 6;
            let b = l.find(" rows").unwrap();
            l[a..b].parse::<usize>().unwrap()
        })
        .sum()
}

/// The first point logged for `entity` at t = 0 (the design position).
fn first_at_zero(text: &str, entity: &str) -> [f64; 3] {
    let at = text
        .find(&format!(" - {entity} - "))
        .unwrap_or_else(|| panic!("{entity} not in the recording"));
    let row = &text[at..][text[at..].find("P0D").unwrap()..];
    triples(row.lines().next().unwrap())[0]
}

/// Run wishbone with `args` in `dir` (they write the recording `file`), expect exit 0, verify
/// the recording and return its printed rows.
fn recorded(tool: &str, dir: &std::path::Path, args: &[&str], file: &str) -> String {
    let (code, _, err) = wishbone(args, dir);
    assert_eq!(code, 0, "{args:?}: {err}");
    let file = dir.join(file);
    verify(tool, &file);
    print_rows(tool, &file)
}

fn stats(tool: &str, file: &std::path::Path) -> String {
    let out = Command::new(tool)
        .args(["rrd", "stats", file.to_str().unwrap()])
        .output()
        .unwrap();
    String::from_utf8_lossy(&out.stdout).into_owned()
}

#[test]
fn simulate_recording_holds_what_the_run_logged() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/default.toml");
    let (code, _, err) = wishbone(
        &[
            "simulate",
            scene.to_str().unwrap(),
            "--rrd",
            "d.rrd",
            "--csv",
            "d.csv",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let rrd = dir.path().join("d.rrd");
    verify(tool, &rrd);
    let st = stats(tool, &rrd);
    for e in [
        "/world/passive/wheel:",
        "/world/passive/upright/urdf/visual_0:",
        "/world/skyhook/lines/coilover/coil:",
        "/world/skyhook/lines/coilover/damper:",
        "/world/passive/linkage/arms:",
        "/world/passive/wheel/tyre:",
        "/world/passive/tire/force:",
        "/world/passive/road/surface:",
        "/plots/ctrl_i_kn/skyhook:",
        "/world/passive/hardpoints:",
        "/plots/body_az_mps2/passive:",
        "/plots/loop_error_mm/skyhook:",
    ] {
        assert!(st.contains(e), "{e} missing from:\n{st}");
    }
    assert!(
        !st.contains("/road/post:"),
        "a post under a tyre on the surface:\n{st}"
    );
    // Rows: every output sample of every signal and case, every 3D frame (100 Hz), and the
    // static rows (view coordinates, per case the visuals, hardpoints and road mesh, a series
    // style per plot, the recording's properties).
    let mut r = csv::Reader::from_path(dir.path().join("d.csv")).unwrap();
    let ncols = r.headers().unwrap().len();
    // Every (signal, case) with samples is a series; a series is plotted by the least and
    // greatest sample of each bucket of `decimate::bucket(n)` samples (its extremes kept:
    // `output::decimate`'s own tests), so the plotted rows are what that keeps of each column.
    let mut columns: std::collections::BTreeMap<(usize, String), Vec<f64>> = Default::default();
    for rec in r.records() {
        let rec = rec.unwrap();
        for c in 2..ncols {
            if !rec[c].is_empty() {
                let v: f64 = rec[c].parse().unwrap();
                columns.entry((c, rec[0].to_string())).or_default().push(v);
            }
        }
    }
    use wishbone::output::decimate;
    let (mut cells, mut all) = (0usize, 0usize);
    for v in columns.values() {
        cells += decimate::indices(v, decimate::bucket(v.len())).len();
        all += v.len();
    }
    assert!(
        cells * 2 < all,
        "3 s at 1 kHz plotted by buckets: {cells} of {all} samples"
    );
    let series = columns.keys().collect::<Vec<_>>();
    let frames_per_case = 3.0f64 / 0.01 + 1.0;
    let cases = 2.0;
    // Per frame: six links; the coilover as coil and damper and the two loop links as lines;
    // contact, force, patch and the road surface around the wheel (no post: the tyre drives on
    // the surface); nine construction
    // entities (arm lines, roll-centre line, instant and roll centres, kingpin axis, side
    // view, side-view centre, scrub and trail, kingpin at the ground); the arms and their
    // edges; the readout. The wheel's path every tenth frame. Static per case: six visuals
    // with their transforms, the tyre, the hardpoints, nine construction styles, three
    // linkage styles, the case's placement and its name.
    let paths_per_case = (frames_per_case / 10.0).ceil();
    let expect = cells as f64
        + frames_per_case * 26.0 * cases
        + paths_per_case * cases
        + 1.0
        + 28.0 * cases
        + series.len() as f64
        + 1.0;
    let number = |key: &str| -> f64 {
        st.lines()
            .find_map(|l| l.strip_prefix(key))
            .map(|v| {
                v.chars()
                    .filter(|c| c.is_ascii_digit())
                    .collect::<String>()
                    .parse()
                    .unwrap()
            })
            .unwrap_or_else(|| panic!("{key} in rrd stats:\n{st}"))
    };
    // The file also holds the viewer layout (the blueprint store): the front three-quarter,
    // front, side and top 3D views, the readout and four plots, each blueprint chunk one row
    // on the "blueprint" timeline.
    assert_eq!(number("ViewBlueprint:class_identifier: "), 9.0);
    // The panels collapsed: the blueprint and selection panels, and the time panel.
    assert_eq!(number("PanelBlueprint:state: "), 2.0, "{st}");
    assert_eq!(number("TimePanelBlueprint:state: "), 1.0, "{st}");
    let rows = number("num_rows = ") - number("blueprint: ");
    assert_eq!(rows, expect, "rows in the recording");
}

#[test]
fn compare_and_kinematics_recordings() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let (code, _, err) = wishbone(
        &[
            "compare",
            root().join("scenes/multibody_bump.toml").to_str().unwrap(),
            "--rrd",
            "c.rrd",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    verify(tool, &dir.path().join("c.rrd"));
    let st = stats(tool, &dir.path().join("c.rrd"));
    for e in [
        "/world/passive/ghost_2dof/body:",
        "/world/skyhook/ghost_2dof/wheel:",
        "/plots/body_az_mps2/passive/quarter_car:",
        "/plots/body_az_mps2/passive/multibody:",
    ] {
        assert!(st.contains(e), "{e} missing");
    }
    let u = root().join("urdf/quarter_car_double_wishbone.urdf");
    let (code, _, err) = wishbone(
        &["kinematics", u.to_str().unwrap(), "--rrd", "k.rrd"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    verify(tool, &dir.path().join("k.rrd"));
    let st = stats(tool, &dir.path().join("k.rrd"));
    assert!(
        st.contains("/world/kinematics/arms:") && st.contains("/plots/kinematics/camber_deg:"),
        "{st}"
    );
    // The sweep's construction lines and readout move with it.
    for e in [
        "/world/kinematics/construction/arm_lines:",
        "/world/kinematics/construction/roll_centre:",
        "/world/kinematics/construction/kingpin_axis:",
        "/readout/kinematics:",
    ] {
        assert!(st.contains(e), "{e} missing from:\n{st}");
    }
}

#[test]
fn recording_errors_are_one_line_and_the_other_outputs_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/seed001_quarter_step.toml");
    let s = scene.to_str().unwrap();
    let (code, _, err) = wishbone(
        &[
            "simulate",
            s,
            "--rrd",
            "no/such/dir/x.rrd",
            "--csv",
            "x.csv",
        ],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("no/such/dir/x.rrd"), "{err}");
    assert!(
        dir.path().join("x.csv").exists(),
        "the CSV is still written"
    );
    // Nothing listens on this port.
    let (code, _, err) = wishbone(
        &["simulate", s, "--connect", "rerun+http://127.0.0.1:9/proxy"],
        dir.path(),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no viewer is listening"), "{err}");
    // A rerun binary of another version on PATH.
    let bin = dir.path().join("bin");
    std::fs::create_dir(&bin).unwrap();
    let fake = bin.join("rerun");
    std::fs::write(&fake, "#!/bin/sh\necho 'rerun-cli 0.35.1'\n").unwrap();
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&fake, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    let path = format!(
        "{}:{}",
        bin.display(),
        std::env::var("PATH").unwrap_or_default()
    );
    let out = Command::new(env!("CARGO_BIN_EXE_wishbone"))
        .args(["simulate", s, "--spawn"])
        .env("PATH", path)
        // A display is named, so the version is what refuses (no viewer starts).
        .env("DISPLAY", ":99")
        .current_dir(dir.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("0.35.1") && err.contains("0.36"), "{err}");
    let (code, _, err) = wishbone(&["simulate", s, "--rrd", "a.rrd", "--spawn"], dir.path());
    assert_eq!(code, 2);
    assert!(err.contains("choose one of"), "{err}");
}

#[test]
fn ctrl_c_closes_the_recording() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = format!(
        "[model]\ntype = \"multibody\"\nurdf = \"{}\"\n[sim]\nduration_s = 600.0\ndt_s = 0.001\n[road]\ntype = \"sine\"\namplitude_m = 0.01\nfrequency_hz = 1.5\n",
        root().join("urdf/quarter_car_double_wishbone.urdf").display()
    );
    std::fs::write(dir.path().join("long.toml"), scene).unwrap();
    let err = interrupted(
        &["simulate", "long.toml", "--rrd", "long.rrd"],
        dir.path(),
        1500,
    );
    assert!(err.contains("interrupted at t ="), "{err}");
    verify(tool, &dir.path().join("long.rrd"));
    // What was computed before the interruption is in the recording: the run streamed its
    // frames and samples in batches as it went (1.5 s of wall time is some 20 000 steps).
    let st = stats(tool, &dir.path().join("long.rrd"));
    assert!(
        st.contains("/plots/body_z_mm/") && st.contains("/tire/contact:"),
        "{st}"
    );
    // At least one live batch (5 s of samples) was plotted before the interruption.
    let text = print_rows(tool, &dir.path().join("long.rrd"));
    let entity = text
        .lines()
        .find_map(|l| {
            let at = l.find(" - /plots/body_z_mm/")?;
            Some(l[at + 3..l[at + 3..].find(" - ")? + at + 3].to_string())
        })
        .unwrap();
    let last = scalar_rows(&text, &entity)
        .iter()
        .map(|r| r.0)
        .fold(0.0, f64::max);
    assert!(
        last >= 4.9,
        "plotted up to {last} s before the interruption"
    );
}

/// `compare` streams too: both models' batches reach the recording while they run, so a
/// comparison stopped by Ctrl-C leaves both models' samples and the multibody's frames.
#[test]
fn compare_streams_both_models_while_they_run() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = format!(
        "[model]\ntype = \"multibody\"\nurdf = \"{}\"\n[sim]\nduration_s = 600.0\ndt_s = 0.001\n[road]\ntype = \"sine\"\namplitude_m = 0.01\nfrequency_hz = 1.5\n[[case]]\nname = \"long\"\n",
        root().join("urdf/quarter_car_double_wishbone.urdf").display()
    );
    std::fs::write(dir.path().join("long.toml"), scene).unwrap();
    let err = interrupted(
        &["compare", "long.toml", "--rrd", "c.rrd"],
        dir.path(),
        2000,
    );
    assert!(err.contains("interrupted at t ="), "{err}");
    verify(tool, &dir.path().join("c.rrd"));
    let st = stats(tool, &dir.path().join("c.rrd"));
    for e in [
        "/plots/body_z_mm/long/multibody:",
        "/plots/body_z_mm/long/quarter_car:",
        "/world/long/ghost_2dof/body:",
        "/world/long/linkage/arms:",
    ] {
        assert!(
            st.contains(e),
            "{e} missing: the comparison did not stream\n{st}"
        );
    }
}

/// The corner of urdf/ with every link renamed (lca, uca, knuckle, hub …) and moved 1.5 m
/// forward: the chassis and the wheel are found by the structure (the rig's slide, the tyre's
/// link), so compare's 2-DOF ghost stands beside this corner's own chassis and wheel.
#[test]
fn compare_ghost_stands_beside_a_renamed_corner() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let mut text =
        std::fs::read_to_string(root().join("urdf/quarter_car_double_wishbone.urdf")).unwrap();
    for (a, b) in [
        ("chassis", "body_shell"),
        ("lower_arm", "lca"),
        ("upper_arm", "uca"),
        ("upright", "knuckle"),
        ("wheel", "hub"),
        ("tie_rod", "track_rod"),
    ] {
        text = text.replace(&format!("\"{a}\""), &format!("\"{b}\""));
    }
    assert!(!text.contains("\"chassis\""));
    // Move the corner forward: a rig written out (a ground and a slide whose origin moves the
    // whole tree) and every world-frame point of the extension.
    let dx = 1.5;
    text = text.replacen(
        "  <link name=\"body_shell\">",
        "  <link name=\"base\"/>\n  <joint name=\"slide\" type=\"prismatic\">\n    <parent link=\"base\"/>\n    <child link=\"body_shell\"/>\n    <origin xyz=\"1.5 0 0\"/>\n    <axis xyz=\"0 0 1\"/>\n    <limit lower=\"-0.5\" upper=\"0.5\" effort=\"1e5\" velocity=\"100\"/>\n  </joint>\n  <link name=\"body_shell\">",
        1,
    );
    let ext = text.find("<wb:ball joint=").unwrap();
    let (head, tail) = text.split_at(ext);
    let mut moved = String::new();
    let mut rest = tail;
    while let Some(i) = rest.find("xyz") {
        let q = i + rest[i..].find('"').unwrap() + 1;
        let e = q + rest[q..].find('"').unwrap();
        let v: Vec<f64> = rest[q..e]
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        moved.push_str(&rest[..q]);
        moved.push_str(&format!("{} {} {}", v[0] + dx, v[1], v[2]));
        rest = &rest[e..];
    }
    moved.push_str(rest);
    let text = format!("{head}{moved}");
    std::fs::write(dir.path().join("renamed.urdf"), &text).unwrap();
    std::fs::write(
        dir.path().join("r.toml"),
        "[model]\ntype = \"multibody\"\nurdf = \"renamed.urdf\"\n[sim]\nduration_s = 0.1\ndt_s = 0.001\n[road]\ntype = \"flat\"\n[[case]]\nname = \"renamed\"\n",
    )
    .unwrap();
    let (code, _, err) = wishbone(&["compare", "r.toml", "--rrd", "r.rrd"], dir.path());
    assert_eq!(code, 0, "{err}");
    verify(tool, &dir.path().join("r.rrd"));
    let text = print_rows(tool, &dir.path().join("r.rrd"));
    // The ghost stands 0.6 m outboard (+y) of the chassis and of the wheel centre.
    let near = |a: [f64; 3], b: [f64; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-5);
    let body = first_at_zero(&text, "/world/renamed/ghost_2dof/body");
    let wheel = first_at_zero(&text, "/world/renamed/ghost_2dof/wheel");
    assert!(near(body, [dx, 0.3 + 0.6, 0.55]), "body ghost at {body:?}");
    assert!(
        near(wheel, [dx, 0.75 + 0.6, 0.30]),
        "wheel ghost at {wheel:?}"
    );
}

/// The front-view construction of a double wishbone at its design position, from the URDF's
/// hardpoints alone (read from the text here): each arm's pivot axis cut at the wheel centre's
/// x, the lines from there through the ball joints meet at the instant centre, the line from
/// the contact patch (the spindle less the tyre radius: the spin axis is level at design)
/// through it meets the centreline y = 0 at the roll centre. Returns (IC, RC) as (y, z).
fn front_view_centres(urdf: &str) -> ((f64, f64), (f64, f64)) {
    let text = std::fs::read_to_string(urdf).unwrap();
    let point = |name: &str| -> [f64; 3] {
        let key = format!("name=\"{name}\" xyz=\"");
        let at = text.find(&key).unwrap() + key.len();
        let xyz: Vec<f64> = text[at..text[at..].find('"').unwrap() + at]
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect();
        [xyz[0], xyz[1], xyz[2]]
    };
    let radius: f64 = {
        let at = text.find("<wb:tire").unwrap();
        let r = text[at..].find("radius=\"").unwrap() + at + 8;
        text[r..text[r..].find('"').unwrap() + r].parse().unwrap()
    };
    let spindle = point("SPINDLE");
    let cut = |f: [f64; 3], b: [f64; 3]| {
        let s = (spindle[0] - f[0]) / (b[0] - f[0]);
        (f[1] + s * (b[1] - f[1]), f[2] + s * (b[2] - f[2]))
    };
    // Where the line through a and b meets the line through c and d (Cramer's rule).
    let meet = |a: (f64, f64), b: (f64, f64), c: (f64, f64), d: (f64, f64)| {
        let (r, s) = ((b.0 - a.0, b.1 - a.1), (d.0 - c.0, d.1 - c.1));
        let t = ((c.0 - a.0) * s.1 - (c.1 - a.1) * s.0) / (r.0 * s.1 - r.1 * s.0);
        (a.0 + t * r.0, a.1 + t * r.1)
    };
    let yz = |p: [f64; 3]| (p[1], p[2]);
    let ic = meet(
        cut(point("LCA_F"), point("LCA_B")),
        yz(point("LCA_U")),
        cut(point("UCA_F"), point("UCA_B")),
        yz(point("UCA_U")),
    );
    let patch = (spindle[1], spindle[2] - radius);
    (ic, meet(patch, ic, (0.0, 0.0), (0.0, 1.0)))
}

/// The construction lines are logged at every 3D frame, and the instant and roll centres
/// drawn at the design position (t = 0, the static equilibrium) are the closed-form ones of
/// the URDF's hardpoints.
#[test]
fn construction_lines_follow_every_frame_and_match_the_kinematics() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/default.toml");
    let (code, _, err) = wishbone(
        &["simulate", scene.to_str().unwrap(), "--rrd", "d.rrd"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let urdf = root().join("urdf/quarter_car_double_wishbone.urdf");
    let (ic, rc) = front_view_centres(urdf.to_str().unwrap());
    let text = print_rows(tool, &dir.path().join("d.rrd"));
    // 3 s of frames at 100 Hz and t = 0: one row each, per entity and case, sent in batches
    // while the run computed (and one static row of style for the construction entities).
    let rows = |entity: &str| chunk_rows(&text, entity);
    for case in ["passive", "skyhook"] {
        for e in [
            "arm_lines",
            "roll_centre_line",
            "instant_centre",
            "roll_centre",
            "kingpin_axis",
        ] {
            let entity = format!("/world/{case}/construction/{e}");
            assert_eq!(rows(&entity), 301 + 1, "{entity}");
        }
        assert_eq!(
            rows(&format!("/readout/{case}")),
            301,
            "the readout of {case}"
        );
    }
    // The recording holds f32 positions: 1e-7 of their size, and the start is the Newton
    // pose at the static travel (its tolerance, ~1e-9 m), so 1e-6 m.
    let v = first_at_zero(&text, "/world/passive/construction/roll_centre");
    let w = first_at_zero(&text, "/world/passive/construction/instant_centre");
    eprintln!(
        "at design: roll centre drawn {:.6} m, closed form {:.6} m; instant centre drawn ({:.6}, {:.6}), closed form ({:.6}, {:.6}) m",
        v[2], rc.1, w[1], w[2], ic.0, ic.1
    );
    assert!((v[2] - rc.1).abs() < 1e-6, "drawn {} vs {}", v[2], rc.1);
    assert!(v[1].abs() < 1e-9, "on the centreline: y = {}", v[1]);
    assert!(
        (w[1] - ic.0).abs() < 1e-6 * ic.0.abs() && (w[2] - ic.1).abs() < 1e-6 * ic.0.abs(),
        "instant centre drawn {w:?} vs {ic:?}"
    );
}

/// The layout opens on the corner: four 3D views whose eyes are framed on the wheel centre
/// (the URDF's SPINDLE): one from the front three-quarter, and front, side and top views
/// looking along −X, −Y and −Z at it.
#[test]
fn the_viewer_opens_framed_on_the_wheel() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/multibody_bump.toml");
    let (code, _, err) = wishbone(
        &["simulate", scene.to_str().unwrap(), "--rrd", "b.rrd"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let wheel = [0.0, 0.75, 0.30]; // SPINDLE in urdf/quarter_car_double_wishbone.urdf
    let text = print_rows(tool, &dir.path().join("b.rrd"));
    // Each EyeControls3D chunk has one row: eye_up, kind, look_target, position.
    let mut eyes = Vec::new();
    for (i, _) in text.match_indices("/EyeControls3D - ") {
        let row = text[i..].lines().find(|l| l.contains("row_")).unwrap();
        let t = triples(row);
        let [up, target, position] = [t[0], t[1], t[2]];
        eyes.push((up, target, position));
    }
    assert_eq!(eyes.len(), 4, "four 3D views with an eye");
    let dir_of = |(_, t, p): &([f64; 3], [f64; 3], [f64; 3])| {
        let d = [p[0] - t[0], p[1] - t[1], p[2] - t[2]];
        let n = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        [d[0] / n, d[1] / n, d[2] / n]
    };
    let near_wheel = |t: [f64; 3]| {
        ((t[0] - wheel[0]).powi(2) + (t[1] - wheel[1]).powi(2) + (t[2] - wheel[2]).powi(2)).sqrt()
            < 0.45
    };
    let along = |axis: usize| {
        eyes.iter()
            .any(|e| dir_of(e)[axis] > 0.999 && near_wheel(e.1))
    };
    assert!(along(0), "a front view along −X at the wheel: {eyes:?}");
    assert!(along(1), "a side view along −Y at the wheel: {eyes:?}");
    assert!(along(2), "a top view along −Z at the wheel: {eyes:?}");
    // The main view: ahead, inboard and above (the linkage before its tyre), looking at the
    // wheel.
    assert!(
        eyes.iter().any(|e| {
            let d = dir_of(e);
            d[0] > 0.3 && d[1] < -0.3 && d[2] > 0.1 && near_wheel(e.1)
        }),
        "a front three-quarter view: {eyes:?}"
    );
}

/// The real corner drawn as what it is, at every 3D frame: the arms as triangles (six
/// vertices a frame) with their edges, the spring as a coil, the damper as body and rod, each
/// stop as a bumper, the contact patch, the side-view construction and scrub/trail markers;
/// the tyre as a torus in its wheel's frame; the wheel centre's path every tenth frame.
#[test]
fn the_corner_is_drawn_as_its_parts() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/real_corner_stops.toml");
    let (code, _, err) = wishbone(
        &[
            "simulate",
            scene.to_str().unwrap(),
            "--set",
            "sim.duration_s=0.3",
            "--rrd",
            "r.rrd",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    verify(tool, &dir.path().join("r.rrd"));
    let text = print_rows(tool, &dir.path().join("r.rrd"));
    let rows = |entity: &str| chunk_rows(&text, entity);
    // 0.3 s of frames at 100 Hz and t = 0; + 1 for a static style row.
    let frames = 31;
    for (e, extra) in [
        ("linkage/arms", 1),
        ("linkage/edges", 1),
        ("lines/coilover/coil", 0),
        ("lines/damper/damper", 0),
        ("lines/bumpstop/bumper", 0),
        ("lines/reboundstop/bumper", 0),
        ("tire/patch", 0),
        ("construction/side_view", 1),
        ("construction/side_instant_centre", 1),
        ("construction/scrub_trail", 1),
        ("construction/kingpin_ground", 1),
    ] {
        let entity = format!("/world/step_up/{e}");
        assert_eq!(rows(&entity), frames + extra, "{entity}");
    }
    assert_eq!(rows("/world/step_up/linkage/wheel_path"), 4 + 1);
    assert_eq!(rows("/world/step_up/wheel/tyre"), 1, "the tyre, static");
    // The arms' mesh has six vertices a frame.
    let arms = text
        .lines()
        .find(|l| {
            l.starts_with("Chunk(")
                && l.contains(" - /world/step_up/linkage/arms - ")
                && !l.contains("static")
        })
        .unwrap_or("");
    assert!(!arms.is_empty(), "the arms' chunk");
}

/// `compare` on a car scene records the car and, as ghosts, the 7-DOF derived from it: its
/// body over the chassis's centre of gravity and its four wheels at the car's wheel centres,
/// at the static position when the run starts, on every 3D frame.
#[test]
fn compare_on_a_car_records_the_seven_dof_as_ghosts() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let sc = root().join("scenes/car_bump_one_side.toml");
    let text = recorded(
        tool,
        dir.path(),
        &[
            "compare",
            sc.to_str().unwrap(),
            "--rrd",
            "c.rrd",
            "--set",
            "sim.duration_s=0.3",
        ],
        "c.rrd",
    );
    let (spec, front, rear) =
        wishbone::model::car::read(&root().join("cars/passenger.toml")).unwrap();
    let st = wishbone::kinematics::car::statics(&spec, &front, &rear, 9.81).unwrap();
    let body = first_at_zero(&text, "/world/left_bump/ghost_7dof/body");
    let want = [0.0, 0.0, spec.cg_height_m + st.heave_m];
    assert!(
        body.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-5),
        "{body:?} vs {want:?}"
    );
    let at = text
        .find(" - /world/left_bump/ghost_7dof/wheels - ")
        .unwrap();
    let row = &text[at..][text[at..].find("P0D").unwrap()..];
    // The row's first cell is the four centres, [[x, y, z], [x, y, z], …], which the print
    // cuts short: the complete ones (the front wheels at least).
    let line = row.lines().next().unwrap();
    let a = line.find("[[").unwrap();
    let cell = &line[a + 2..];
    let cell = &cell[..cell.find('┆').unwrap_or(cell.len())];
    let wheels: Vec<Vec<f64>> = cell
        .split("], [")
        .filter_map(|t| {
            let v: Vec<f64> = t.split(',').filter_map(|x| x.trim().parse().ok()).collect();
            (v.len() == 3).then_some(v)
        })
        .collect();
    assert!(wheels.len() >= 2, "{line}");
    let r = front.tire.as_ref().unwrap().radius;
    for (k, w) in wheels.iter().enumerate() {
        let c = st.contact_m[k];
        assert!(
            (w[0] - c[0]).abs() < 1e-5
                && (w[1] - c[1]).abs() < 1e-5
                && (w[2] - c[2] - r).abs() < 1e-5,
            "wheel {k}: {w:?} over the patch {c:?}"
        );
    }
    // One ghost per 3D frame (every 10 ms over 0.3 s), like the car's own links.
    let frames = chunk_rows(&text, "/world/left_bump/chassis");
    assert!(frames >= 30, "{frames}");
    // (and its label, static)
    assert_eq!(
        chunk_rows(&text, "/world/left_bump/ghost_7dof/body"),
        frames + 1
    );
    // The road strip under each wheel and each corner's arms, as in a simulation's recording.
    for c in ["fl", "fr", "rl", "rr"] {
        for e in ["road/surface", "linkage/arms", "construction/roll_centre"] {
            let entity = format!("/world/left_bump/{c}/{e}");
            assert!(chunk_rows(&text, &entity) > 0, "{entity} missing");
        }
    }
}

/// Each case keeps one colour in every plot of the viewer, the PNG plots' colour for it
/// (`output::palette`, case k of the scene in order): the SeriesLines of every signal.
#[test]
fn a_case_has_one_colour_in_every_plot() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/default.toml");
    let (code, _, err) = wishbone(
        &["simulate", scene.to_str().unwrap(), "--rrd", "d.rrd"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let text = print_rows(tool, &dir.path().join("d.rrd"));
    for (k, case) in ["passive", "skyhook"].iter().enumerate() {
        let [r, g, b] = wishbone::output::palette::case(k);
        let want = (u32::from(r) << 24 | u32::from(g) << 16 | u32::from(b) << 8 | 0xff).to_string();
        let mut seen = 0;
        for chunk in text.split("Chunk(").filter(|c| {
            c.lines()
                .next()
                .is_some_and(|l| l.contains(" - /plots/") && l.contains(&format!("/{case} - ")))
                && c.contains("SeriesLines:colors")
        }) {
            let row = chunk.lines().find(|l| l.contains("row_")).unwrap();
            let colour = row
                .split('┆')
                .nth(1)
                .unwrap()
                .trim()
                .trim_matches(['[', ']']);
            assert_eq!(colour, want, "{case}: {}", chunk.lines().next().unwrap());
            seen += 1;
        }
        assert!(seen >= 10, "{case}: {seen} series");
    }
}

/// A design study's recording: the designed linkage in the kinematics layout and the original
/// one beside it in grey, one row per travel point of the study's grid each.
#[test]
fn design_recording_draws_both_linkages() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let study = root().join("studies/roll_centre.toml");
    let text = recorded(
        tool,
        dir.path(),
        &["design", study.to_str().unwrap(), "--rrd", "d.rrd", "-q"],
        "d.rrd",
    );
    // One row per travel (41), and for the arms and the curve their static style.
    for (e, rows) in [
        ("/world/kinematics/arms", 42),
        ("/world/kinematics/before", 41),
        ("/plots/kinematics/roll_centre_z_mm", 42),
    ] {
        assert_eq!(chunk_rows(&text, e), rows, "{e}");
    }
}

/// The layout's plots show what the recording holds: every time-series view's origin is an
/// entity the recording logged, for a simulation, a kinematics sweep (its curves against
/// travel: camber, toe, caster, roll centre, motion ratio), a rack sweep and a design study;
/// the kinematics readout names its curves in words and rounds them (no `_` for markdown to
/// turn into italics, no 1e-15).
#[test]
fn every_plot_of_the_layout_has_data() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let corner = root().join("urdf/quarter_car_double_wishbone.urdf");
    let rack = root().join("urdf/corner_separate_damper.urdf");
    let default = root().join("scenes/default.toml");
    let study = root().join("studies/bump_steer.toml");
    let runs: [(&str, Vec<&str>, &[&str]); 4] = [
        (
            "s.rrd",
            vec!["simulate", default.to_str().unwrap()],
            &["body_az_mps2"],
        ),
        (
            "k.rrd",
            vec!["kinematics", corner.to_str().unwrap()],
            &[
                "kinematics/camber_deg",
                "kinematics/toe_deg",
                "kinematics/roll_centre_z_mm",
            ],
        ),
        (
            "r.rrd",
            vec!["kinematics", rack.to_str().unwrap(), "--rack=-0.03:0.03"],
            &["kinematics/steer_deg", "kinematics/rack_ratio_mm_per_deg"],
        ),
        (
            "d.rrd",
            vec!["design", study.to_str().unwrap()],
            &["kinematics/toe_deg"],
        ),
    ];
    for (file, args, must) in runs {
        let mut a = args.clone();
        a.extend(["--rrd", file, "-q"]);
        let (code, _, err) = wishbone(&a, dir.path());
        assert_eq!(code, 0, "{a:?}: {err}");
        let path = dir.path().join(file);
        verify(tool, &path);
        let text = print_rows(tool, &path);
        let st = stats(tool, &path);
        let origins: Vec<String> = text
            .lines()
            .filter(|l| l.contains("[TimeSeries]"))
            .filter_map(|l| {
                let last = l.rfind('[')?;
                Some(l[last + 1..l[last..].find(']')? + last].to_string())
            })
            .collect();
        assert!(origins.len() >= 4, "{file}: {origins:?}");
        for o in &origins {
            assert!(
                st.contains(&format!("/{o}")),
                "{file}: a plot of {o}, which is not logged"
            );
        }
        // A plot of its own (its origin) or one of a plot's curves (its query).
        for m in must {
            assert!(
                origins.iter().any(|o| o == &format!("plots/{m}"))
                    || text.contains(&format!("+ $origin/{m}/**")),
                "{file}: no plot of {m}"
            );
        }
        if file != "s.rrd" {
            // The first readout's lines (the print shows a cell's first lines).
            let at = text
                .find("**kinematics** at")
                .unwrap_or_else(|| panic!("{file}: no readout"));
            let doc: String = text[at..].lines().take(6).collect::<Vec<_>>().join("\n");
            assert!(
                doc.contains("- camber: ") || doc.contains("- steer: "),
                "{doc}"
            );
            assert!(
                !doc.contains("_deg") && !doc.contains("_m:") && !doc.contains("e-1"),
                "{doc}"
            );
        }
    }
}

/// A car's recording plots its four corners together: each corner's deflection and tyre force
/// named by its corner (`left_bump FL` …), in shades of the case's colour that tell them apart
/// (front left the case's colour itself), and the layout's plots hold all four.
#[test]
fn a_car_s_four_corners_share_its_plots_named_and_shaded() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/car_bump_one_side.toml");
    let (code, _, err) = wishbone(
        &["simulate", scene.to_str().unwrap(), "--rrd", "c.rrd", "-q"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let text = print_rows(tool, &dir.path().join("c.rrd"));
    let mut colours = Vec::new();
    for c in ["fl", "fr", "rl", "rr"] {
        for sig in ["tire_force_kn", "susp_defl_mm"] {
            let entity = format!(" - /plots/{c}_{sig}/left_bump - ");
            let chunk = text
                .split("Chunk(")
                .find(|k| {
                    k.lines().next().is_some_and(|l| l.contains(&entity))
                        && k.contains("SeriesLines:names")
                })
                .unwrap_or_else(|| panic!("{entity}: no series style"));
            let row = chunk.lines().find(|l| l.contains("row_")).unwrap();
            let cells: Vec<&str> = row.split('┆').map(|s| s.trim()).collect();
            let name = format!("left_bump {}", c.to_uppercase());
            assert!(cells[2].contains(&name), "{entity}: {row}");
            colours.push(cells[1].trim_matches(['[', ']']).to_string());
        }
    }
    let [r, g, b] = wishbone::output::palette::case(0);
    let case = (u32::from(r) << 24 | u32::from(g) << 16 | u32::from(b) << 8 | 0xff).to_string();
    assert_eq!(colours[0], case, "front left is the case's colour");
    let mut distinct: Vec<&String> = colours.iter().step_by(2).collect();
    distinct.dedup();
    assert_eq!(distinct.len(), 4, "four shades: {colours:?}");
    // The layout: one plot of the corners' deflections, one of their tyre forces (the printed
    // query list is cut after its first entries).
    for sig in ["susp_defl_mm", "tire_force_kn"] {
        let q = format!("[+ $origin/fl_{sig}/**, + $origin/fr_{sig}/**, + $origin/rl_");
        assert!(text.contains(&q), "the layout lacks {q}");
    }
}

/// The (time s, value) rows of an entity's `Scalars` chunks, in the printed order.
fn scalar_rows(text: &str, entity: &str) -> Vec<(f64, f64)> {
    let tail = format!(" - {entity} - ");
    let mut out = Vec::new();
    for chunk in text.split("\nChunk(").skip(1) {
        let head = chunk.lines().next().unwrap_or("");
        if !head.contains(&tail) || !chunk.contains("Scalars:scalars") {
            continue;
        }
        for l in chunk.lines().filter(|l| l.contains("row_")) {
            let cells: Vec<&str> = l.split('┆').map(|c| c.trim()).collect();
            let v = cells[2].trim_matches(['[', ']', ' ', '│']);
            if let Ok(v) = v.parse::<f64>() {
                out.push((print_time(cells[1]), v));
            }
        }
    }
    out
}

/// Every text document's full text in a recording (the printer cuts cells short): the
/// .rrd decoded by rerun's own decoder, each chunk's debug form searched for the documents.
fn documents(file: &std::path::Path) -> String {
    use rerun::external::re_log_encoding::Decoder;
    use rerun::external::re_log_types::LogMsg;
    let reader = std::io::BufReader::new(std::fs::File::open(file).unwrap());
    let mut out = String::new();
    for msg in Decoder::<LogMsg>::decode_lazy(reader) {
        if let Ok(LogMsg::ArrowMsg(_, m)) = msg {
            let s = format!("{:?}", m.batch);
            if s.contains("TextDocument") {
                out.push_str(&s);
            }
        }
    }
    out
}

/// A printed row's time cell (`P0D`, `PT0.01S`), s.
fn print_time(cell: &str) -> f64 {
    match cell {
        "P0D" => 0.0,
        c => c
            .trim_start_matches("PT")
            .trim_end_matches('S')
            .parse()
            .unwrap(),
    }
}

/// A CSV's column `signal` of `case` (and `model`, in a comparison's) by time (ms, rounded).
fn csv_column(
    path: &std::path::Path,
    case: &str,
    model: &str,
    signal: &str,
) -> std::collections::HashMap<i64, f64> {
    let mut r = csv::Reader::from_path(path).unwrap();
    let h = r.headers().unwrap().clone();
    let col = h.iter().position(|n| n == signal).unwrap();
    // A comparison's CSV names the model in its second column; a simulation's has none.
    let tidy = &h[1] == "model";
    let time = if tidy { 2 } else { 1 };
    r.records()
        .map(|x| x.unwrap())
        .filter(|x| &x[0] == case && (!tidy || &x[1] == model))
        .filter(|x| !x[col].is_empty())
        .map(|x| {
            let t: f64 = x[time].parse().unwrap();
            ((t * 1e3).round() as i64, x[col].parse().unwrap())
        })
        .collect()
}

/// Compare's recording beside the runs: every case's difference (multibody − 2-DOF body
/// acceleration) sample by sample as the CSV has it, the NRMSE table with the figures the
/// JSON report gives, each plot in its shown unit (mm, kN: the CSV's SI values scaled), a
/// layout with the difference plot and the table, and the URDF's own shapes of the drawn
/// links hidden in every 3D view.
#[test]
fn compare_shows_the_difference_and_nrmse_in_reading_units() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/default.toml");
    let (code, out, err) = wishbone(
        &[
            "compare",
            scene.to_str().unwrap(),
            "--rrd",
            "c.rrd",
            "--csv",
            "c.csv",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let json: serde_json::Value = serde_json::from_str(&out).unwrap();
    let file = dir.path().join("c.rrd");
    verify(tool, &file);
    let text = print_rows(tool, &file);
    let csv = dir.path().join("c.csv");
    let cases: Vec<(&String, &serde_json::Value)> = json
        .as_object()
        .unwrap()
        .iter()
        .filter(|(k, _)| *k != "equivalent")
        .collect();
    assert!(cases.len() >= 2);
    let docs = documents(&file);
    let table = &docs[docs
        .find("NRMSE, multibody against 2-DOF")
        .expect("no NRMSE table")..];
    for (name, c) in cases {
        // Accelerations as compare holds them: each model's velocity's change over each 1 ms
        // output interval (the first sample its own).
        let mean = |model: &str| {
            let a = csv_column(&csv, name, model, "body_az_mps2");
            let v = csv_column(&csv, name, model, "body_vz_mps");
            move |k: i64| match v.get(&(k - 1)) {
                Some(p) => (v[&k] - p) / 1e-3,
                None => a[&k],
            }
        };
        let (mb, qc) = (mean("multibody"), mean("quarter_car"));
        let diff = scalar_rows(&text, &format!("/plots/difference/{name}"));
        assert!(diff.len() > 100, "{name}: {} difference rows", diff.len());
        for (t, v) in &diff {
            let k = (t * 1e3).round() as i64;
            let want = mb(k) - qc(k);
            assert!(
                (v - want).abs() <= 1e-9 * (1.0 + want.abs()),
                "{name} at {t}: {v} vs {want}"
            );
        }
        let row = format!(
            "| {name} | {:.1} % |",
            100.0 * c["nrmse_body_az"].as_f64().unwrap()
        );
        assert!(table.contains(&row), "{row} not in the table");
        for (sig, shown, scale, model) in [
            ("susp_defl_m", "susp_defl_mm", 1e3, "multibody"),
            ("tire_force_n", "tire_force_kn", 1e-3, "quarter_car"),
        ] {
            let si = csv_column(&csv, name, model, sig);
            let rows = scalar_rows(&text, &format!("/plots/{shown}/{name}/{model}"));
            assert!(rows.len() > 100, "{shown}/{name}/{model}");
            for (t, v) in rows {
                let want = si[&((t * 1e3).round() as i64)] * scale;
                assert!(
                    (v - want).abs() <= 1e-9 * (1.0 + want.abs()),
                    "{shown} at {t}: {v} vs {want}"
                );
            }
        }
    }
    // The layout: the difference plot, the table, plots titled in their units.
    assert!(
        text.contains("[plots/difference]"),
        "no difference plot in the layout"
    );
    assert!(
        text.contains("[readout/nrmse]"),
        "no NRMSE view in the layout"
    );
    assert!(text.contains("suspension deflection (mm)") && text.contains("tyre force (kN)"));
    // Each 3D view hides the arms' and upright's own URDF boxes (drawn from the hardpoints).
    for link in ["upper_arm", "lower_arm", "upright"] {
        let hidden = format!("/ViewContents/overrides/world/passive/{link}/urdf/visualizers");
        let views = text
            .split("\nChunk(")
            .filter(|k| {
                let head = k.lines().next().unwrap_or("");
                head.contains(&hidden) && k.contains("EntityBehavior:visible")
            })
            .count();
        assert_eq!(views, 4, "{hidden}: hidden in {views} 3D views");
    }
    // The side and top views show the centres' and ghosts' labels on hover only (they fell on
    // the tyre there): a Points3D / Boxes3D visualizer override with show_labels false.
    for (entity, arch) in [
        ("world/passive/construction/roll_centre", "Points3D"),
        ("world/passive/construction/instant_centre", "Points3D"),
        ("world/passive/ghost_2dof/wheel", "Boxes3D"),
    ] {
        let at = format!("/ViewContents/overrides/{entity}/visualizers/");
        let views = text
            .split("\nChunk(")
            .filter(|k| {
                k.lines().next().unwrap_or("").contains(&at)
                    && k.contains(&format!("{arch}:show_labels"))
            })
            .count();
        assert_eq!(views, 2, "{entity}: labels on hover in {views} views");
    }
    let st = stats(tool, &file);
    assert!(st.contains("/world/passive/upright/urdf/visual_0:"), "{st}");
}

/// `compare --explain` puts its ladder below the NRMSE table: every case's rungs with the
/// NRMSE, step and share the JSON reports.
#[test]
fn compare_explain_puts_the_ladder_in_the_nrmse_panel() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/default.toml");
    let (code, out, err) = wishbone(
        &[
            "compare",
            scene.to_str().unwrap(),
            "--explain",
            "--rrd",
            "e.rrd",
            "--json",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let json: serde_json::Value = serde_json::from_str(&out).unwrap();
    let file = dir.path().join("e.rrd");
    verify(tool, &file);
    let docs = documents(&file);
    let at = docs
        .find("Why they part: the ladder")
        .expect("no ladder in the panel");
    let table = &docs[at..];
    let pct = |v: &serde_json::Value| format!("{:.3} %", 100.0 * v.as_f64().unwrap());
    let ladders = json["explain"].as_object().unwrap();
    assert!(!ladders.is_empty());
    for (case, l) in ladders {
        for r in l["rungs"].as_array().unwrap() {
            let row = format!(
                "| {case} | {} | {} | {} | {} |",
                r["key"].as_str().unwrap(),
                r["effect"].as_str().unwrap(),
                pct(&r["nrmse"][0]),
                pct(&r["step"][0])
            );
            assert!(table.contains(&row), "{row} not in the panel");
        }
    }
}

/// The car's attitude view: its body turned by 20 × the roll and pitch the run wrote (about
/// the start's centre of gravity), a view named for the factor, and the construction lines'
/// centres labelled by corner.
#[test]
fn the_car_s_attitude_view_exaggerates_its_roll_and_pitch() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let scene = root().join("scenes/car_bump_one_side.toml");
    let (code, _, err) = wishbone(
        &[
            "simulate",
            scene.to_str().unwrap(),
            "--rrd",
            "c.rrd",
            "--csv",
            "c.csv",
            "-q",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let text = print_rows(tool, &dir.path().join("c.rrd"));
    let csv = dir.path().join("c.csv");
    let roll = csv_column(&csv, "left_bump", "car", "roll_rad");
    let pitch = csv_column(&csv, "left_bump", "car", "pitch_rad");
    let gain = wishbone::output::blueprint::ATTITUDE_GAIN;
    let chunk = text
        .split("\nChunk(")
        .find(|k| {
            k.lines()
                .next()
                .unwrap_or("")
                .contains(" - /attitude/left_bump/body - ")
                && k.contains("Boxes3D:quaternions")
        })
        .expect("no attitude box");
    let (mut n, mut peak) = (0, 0.0f64);
    for l in chunk.lines().filter(|l| l.contains("row_")) {
        let cells: Vec<&str> = l.split('┆').map(|c| c.trim()).collect();
        let t = print_time(cells[1]);
        let k = (t * 1e3).round() as i64;
        let q: Vec<f64> = l[l.rfind("[[").unwrap() + 2..l.rfind("]]").unwrap()]
            .split(',')
            .map(|x| x.trim().parse().unwrap())
            .collect();
        let want =
            nalgebra::UnitQuaternion::from_euler_angles(gain * roll[&k], gain * pitch[&k], 0.0);
        let got = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q[3], q[0], q[1], q[2],
        ));
        assert!(got.angle_to(&want) < 1e-6, "t {t}: {got:?} vs {want:?}");
        peak = peak.max(roll[&k].abs());
        n += 1;
    }
    assert!(n >= 30, "{n} attitude frames");
    assert!(peak > 1e-3, "the bump rolls the car: {peak} rad");
    assert!(
        text.contains(&format!("roll and pitch ×{gain:.0}")),
        "the factor is not on screen"
    );
    for c in ["FL", "FR", "RL", "RR"] {
        assert!(text.contains(&format!("{c} RC")), "no {c} RC label");
    }
}

/// The kinematics recording draws the corner as its parts at every travel: the tyre on its
/// moving wheel, the coilover, the ground, arms, upright, tie rod and kingpin axis each in
/// its own colour, the instant centre labelled (out of the views, as its distance and an
/// arrow toward it), and each curve named in words.
#[test]
fn the_kinematics_recording_draws_the_corner_as_its_parts() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let urdf = root().join("urdf/quarter_car_double_wishbone.urdf");
    let text = recorded(
        tool,
        dir.path(),
        &["kinematics", urdf.to_str().unwrap(), "--rrd", "k.rrd", "-q"],
        "k.rrd",
    );
    let steps = chunk_rows(&text, "/world/kinematics/wheel") - 1;
    assert!(steps > 20, "{steps} travels");
    for e in [
        "coilover/coil",
        "coilover/damper",
        "upright",
        "tie_rod",
        "construction/instant_centre",
    ] {
        let rows = chunk_rows(&text, &format!("/world/kinematics/{e}"));
        assert!(rows >= steps, "{e}: {rows} rows for {steps} travels");
    }
    for e in ["wheel/tyre", "ground"] {
        assert_eq!(
            chunk_rows(&text, &format!("/world/kinematics/{e}")),
            1,
            "{e}"
        );
    }
    // Each part's static colour, all different.
    let colour = |e: &str| -> String {
        let chunk = text
            .split("\nChunk(")
            .find(|k| {
                k.lines()
                    .next()
                    .unwrap_or("")
                    .contains(&format!(" - /world/kinematics/{e} - "))
                    && k.contains("LineStrips3D:colors")
                    && !k.contains("LineStrips3D:strips")
            })
            .unwrap_or_else(|| panic!("{e}: no style"));
        let row = chunk.lines().find(|l| l.contains("row_")).unwrap();
        row.split('┆').nth(1).unwrap().trim().to_string()
    };
    let mut colours: Vec<String> = [
        "arms",
        "upright",
        "tie_rod",
        "construction/kingpin_axis",
        "coilover/coil",
    ]
    .iter()
    .map(|e| colour(e))
    .collect();
    colours.sort();
    colours.dedup();
    assert_eq!(colours.len(), 5, "{colours:?}");
    // This corner's instant centre is far outboard: marked at the views' edge with its distance.
    let label = text
        .lines()
        .find(|l| l.contains("IC ") && l.contains(" m →"))
        .expect("no instant-centre label with its distance");
    let d: f64 = label[label.find("IC ").unwrap() + 3..label.find(" m →").unwrap()]
        .trim()
        .parse()
        .unwrap();
    assert!(d > 1.5, "{d}");
    assert!(text.contains("/world/kinematics/construction/instant_centre/arrow"));
    for name in ["camber", "toe", "roll centre z"] {
        assert!(text.contains(&format!("[{name}]")), "no curve named {name}");
    }
}

/// The style cells (colour, then the other columns) of the static `kind` (`SeriesLines`,
/// `SeriesPoints`) chunk of `entity`.
fn series_style(text: &str, entity: &str, kind: &str) -> Option<Vec<String>> {
    let chunk = text.split("\nChunk(").find(|k| {
        k.lines()
            .next()
            .unwrap_or("")
            .contains(&format!(" - {entity} - "))
            && k.contains(&format!("{kind}:colors"))
    })?;
    let row = chunk.lines().find(|l| l.contains("row_"))?;
    Some(
        row.split('┆')
            .skip(1)
            .map(|c| c.trim().trim_matches(['[', ']', ' ', '│']).to_string())
            .collect(),
    )
}

/// An sRGB colour as rerun prints it (0xRRGGBBAA as an integer).
fn printed(c: [u8; 3]) -> String {
    (u32::from(c[0]) << 24 | u32::from(c[1]) << 16 | u32::from(c[2]) << 8 | 0xff).to_string()
}

/// The (travel mm, value) rows of an entity's `Scalars` chunks logged on a sequence timeline
/// (cells: row id, log time, travel, value).
fn travel_rows(text: &str, entity: &str) -> Vec<(i64, f64)> {
    let tail = format!(" - {entity} - ");
    let mut out = Vec::new();
    for chunk in text.split("\nChunk(").skip(1) {
        let head = chunk.lines().next().unwrap_or("");
        if !head.contains(&tail) || !chunk.contains("Scalars:scalars") {
            continue;
        }
        for l in chunk.lines().filter(|l| l.contains("row_")) {
            let cells: Vec<&str> = l.split('┆').map(|c| c.trim()).collect();
            let v = cells[3].trim_matches(['[', ']', ' ', '│']);
            out.push((cells[2].parse().unwrap(), v.parse().unwrap()));
        }
    }
    out
}

/// A design study's recording puts each targeted curve in a plot of its own with the curve
/// before and after the move and the target (issue 36: only the moved curves were drawn). On
/// the shipped roll-centre study, checked against the study file and the run's own CSV: the
/// before and after rows are the CSV's curves (in the plot's unit), the roll-centre target
/// its 90 mm at 0 mm of travel, the toe band its two edges over the 41 travels, the camber
/// slope a line of -0.019 °/mm through the moved curve's centroid; each drawn in its
/// quantity's colour (before faded toward grey), the target as markers.
#[test]
fn a_design_recording_plots_each_target_with_its_curve_before_and_after() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let study = root().join("studies/roll_centre.toml");
    let text = recorded(
        tool,
        dir.path(),
        &[
            "design",
            study.to_str().unwrap(),
            "--rrd",
            "d.rrd",
            "--csv",
            "d.csv",
            "-q",
        ],
        "d.rrd",
    );
    let csv = std::fs::read_to_string(dir.path().join("d.csv")).unwrap();
    let head: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let column = |case: &str, name: &str| -> Vec<f64> {
        let j = head.iter().position(|h| *h == name).unwrap();
        csv.lines()
            .skip(1)
            .filter(|l| l.starts_with(&format!("{case},")))
            .map(|l| l.split(',').nth(j).unwrap().parse().unwrap())
            .collect()
    };
    let travel_mm: Vec<i64> = column("before", "travel_m")
        .iter()
        .map(|t| (t * 1e3).round() as i64)
        .collect();
    assert_eq!(travel_mm.len(), 41);
    let origins: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("[TimeSeries]"))
        .filter_map(|l| l.rsplit('[').next()?.split(']').next())
        .collect();
    for (curve, key, scale) in [
        ("roll_centre_z_m", "roll_centre_z_mm", 1e3),
        ("camber_deg", "camber_deg", 1.0),
        ("toe_deg", "toe_deg", 1.0),
    ] {
        assert!(
            origins.contains(&format!("plots/kinematics/{key}").as_str()),
            "{curve}: no plot of its own in {origins:?}"
        );
        for (case, entity) in [
            ("before", format!("/plots/kinematics/{key}/before")),
            ("after", format!("/plots/kinematics/{key}")),
        ] {
            let rows = travel_rows(&text, &entity);
            let want = column(case, curve);
            assert_eq!(rows.len(), 41, "{entity}");
            for ((x, v), (t, w)) in rows.iter().zip(travel_mm.iter().zip(&want)) {
                assert_eq!(x, t, "{entity}");
                assert!(
                    (v - w * scale).abs() <= 1e-12 * (1.0 + (w * scale).abs()),
                    "{entity} at {x} mm: {v} against the CSV's {w}"
                );
            }
        }
        let q = wishbone::output::palette::quantity(curve);
        let after =
            series_style(&text, &format!("/plots/kinematics/{key}"), "SeriesLines").unwrap();
        let before = series_style(
            &text,
            &format!("/plots/kinematics/{key}/before"),
            "SeriesLines",
        )
        .unwrap();
        assert_eq!(after[0], printed(q), "{curve} after: {after:?}");
        assert_eq!(
            before[0],
            printed(wishbone::output::palette::before(q)),
            "{curve}"
        );
        assert!(after.iter().any(|c| c.ends_with(" after")), "{after:?}");
        assert!(before.iter().any(|c| c.ends_with(" before")), "{before:?}");
    }
    // The targets, from the study file: roll centre 0.090 m at 0 mm, camber slope -0.019 °/mm
    // over the study's travel, toe within [-0.02, 0.02] over it.
    let rc = travel_rows(&text, "/plots/kinematics/roll_centre_z_mm/target_0");
    assert_eq!(rc.len(), 1);
    assert_eq!(rc[0].0, 0);
    assert!((rc[0].1 - 90.0).abs() < 1e-9, "{rc:?}");
    for (edge, want) in [("low", -0.02), ("high", 0.02)] {
        let rows = travel_rows(&text, &format!("/plots/kinematics/toe_deg/target_2_{edge}"));
        let xs: Vec<i64> = rows.iter().map(|r| r.0).collect();
        assert_eq!(xs, travel_mm, "toe {edge}");
        assert!(rows.iter().all(|r| r.1 == want), "toe {edge}: {rows:?}");
    }
    let cam = travel_rows(&text, "/plots/kinematics/camber_deg/target_1");
    assert_eq!(cam.len(), 41);
    let xs: Vec<f64> = column("before", "travel_m")
        .iter()
        .map(|t| t * 1e3)
        .collect();
    let n = xs.len() as f64;
    let (xm, ym) = (
        xs.iter().sum::<f64>() / n,
        cam.iter().map(|r| r.1).sum::<f64>() / n,
    );
    let slope = xs
        .iter()
        .zip(&cam)
        .map(|(x, r)| (x - xm) * (r.1 - ym))
        .sum::<f64>()
        / xs.iter().map(|x| (x - xm).powi(2)).sum::<f64>();
    assert!((slope + 0.019).abs() < 1e-12, "camber target slope {slope}");
    let after_mean = column("after", "camber_deg").iter().sum::<f64>() / n;
    assert!((ym - after_mean).abs() < 1e-12, "{ym} {after_mean}");
    for t in [
        "roll_centre_z_mm/target_0",
        "camber_deg/target_1",
        "toe_deg/target_2_low",
    ] {
        let style = series_style(&text, &format!("/plots/kinematics/{t}"), "SeriesPoints")
            .unwrap_or_else(|| panic!("{t}: not drawn as markers"));
        assert_eq!(style[0], printed(wishbone::output::palette::TARGET), "{t}");
        assert!(
            style.iter().any(|c| c.starts_with("target[")),
            "{t}: {style:?}"
        );
    }
}

/// One quantity is one colour in every recording kind that draws curves by quantity
/// (issue 36: camber and toe were orange and purple in a kinematics recording, blue and red in
/// a design recording): a wheel-travel sweep, a rack sweep and a design study colour camber
/// and toe alike, with `palette::quantity`'s colours, the two apart.
#[test]
fn one_quantity_is_one_colour_in_every_recording_kind() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let corner = root().join("urdf/quarter_car_double_wishbone.urdf");
    let rack = root().join("urdf/corner_separate_damper.urdf");
    let study = root().join("studies/bump_steer.toml");
    let runs: [(&str, Vec<&str>); 3] = [
        ("k.rrd", vec!["kinematics", corner.to_str().unwrap()]),
        (
            "r.rrd",
            vec!["kinematics", rack.to_str().unwrap(), "--rack=-0.03:0.03"],
        ),
        ("d.rrd", vec!["design", study.to_str().unwrap()]),
    ];
    let camber = printed(wishbone::output::palette::quantity("camber_deg"));
    let toe = printed(wishbone::output::palette::quantity("toe_deg"));
    assert_ne!(camber, toe);
    for (file, args) in runs {
        let mut a = args.clone();
        a.extend(["--rrd", file, "-q"]);
        let text = recorded(tool, dir.path(), &a, file);
        for (curve, want) in [("camber_deg", &camber), ("toe_deg", &toe)] {
            let style = series_style(&text, &format!("/plots/kinematics/{curve}"), "SeriesLines")
                .unwrap_or_else(|| panic!("{file}: {curve} has no style"));
            assert_eq!(&style[0], want, "{file}: {curve} {style:?}");
        }
    }
}

/// The rows of `entity`'s temporal chunk holding `component` (`Arrows3D:vectors` …): each
/// row's time (s) and its `[[x, y, z]]` cells in order (for a strip, its first points: the
/// printer cuts a long cell).
fn rows_of(text: &str, entity: &str, component: &str) -> Vec<(f64, Vec<[f64; 3]>)> {
    let tail = format!(" - {entity} - ");
    let mut out = Vec::new();
    for chunk in text.split("\nChunk(").skip(1) {
        let head = chunk.lines().next().unwrap_or("");
        if !head.contains(&tail) || !chunk.contains(component) || !chunk.contains("sim_time") {
            continue;
        }
        for l in chunk.lines().filter(|l| l.contains("row_")) {
            let cells: Vec<&str> = l.split('┆').map(|c| c.trim()).collect();
            // Every innermost `[x, y, z]` after the time cell (a strip's `[[[x, y, z], …`
            // cut short ends in a partial one, left out).
            let rest = &l[l.find(cells[1]).unwrap() + cells[1].len()..];
            let pts = rest
                .split('[')
                .filter_map(|p| {
                    let v: Vec<f64> = p
                        .split(']')
                        .next()?
                        .split(',')
                        .map(|x| x.trim().parse().ok())
                        .collect::<Option<_>>()?;
                    (v.len() == 3 && p.contains(']')).then(|| [v[0], v[1], v[2]])
                })
                .collect();
            out.push((print_time(cells[1]), pts));
        }
    }
    out
}

/// The quaternions (x, y, z, w) of `entity`'s temporal `Transform3D` rows, by time (s).
fn quaternions_of(text: &str, entity: &str) -> Vec<(f64, [f64; 4], [f64; 3])> {
    let tail = format!(" - {entity} - ");
    let mut out = Vec::new();
    for chunk in text.split("\nChunk(").skip(1) {
        let head = chunk.lines().next().unwrap_or("");
        if !head.contains(&tail) || !chunk.contains("Transform3D:quaternion") {
            continue;
        }
        for l in chunk.lines().filter(|l| l.contains("row_")) {
            let cells: Vec<&str> = l.split('┆').map(|c| c.trim()).collect();
            let q: Vec<f64> = cells[2]
                .trim_matches(['[', ']'])
                .split(',')
                .map(|x| x.trim().parse().unwrap())
                .collect();
            let t: Vec<f64> = cells[3]
                .trim_matches(['[', ']', ' ', '│'])
                .split(',')
                .map(|x| x.trim().parse().unwrap())
                .collect();
            out.push((
                print_time(cells[1]),
                [q[0], q[1], q[2], q[3]],
                [t[0], t[1], t[2]],
            ));
        }
    }
    out
}

/// A `.tir` file's numeric keys (`PDY1 = 0.8785 $ comment`).
fn tir_keys(path: &std::path::Path) -> std::collections::HashMap<String, f64> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .filter_map(|l| {
            let l = l.split(['$', '!']).next()?;
            let (k, v) = l.split_once('=')?;
            Some((k.trim().to_uppercase(), v.trim().parse().ok()?))
        })
        .collect()
}

/// A handling car's top view: per case the car, its path and its footprint; per corner one
/// in-plane force arrow, one normal-load arrow and one friction ellipse (four of each, no
/// more), at every frame: the force arrow is the CSV's (fx, fy) times the scale in the tyre's
/// axes, the load the CSV's normal load, the ellipse's semi-axes the peak forces computed here
/// from the `.tir`'s coefficients at the CSV's load on the scene's road friction (0.8), the
/// car at the CSV's path and yaw, and each tyre turned to its heading (the front-left's within
/// a degree of the yaw plus the road-wheel steer in the turn). The layout has the top view
/// following the car and the handling plots.
#[test]
fn a_handling_car_s_top_view_draws_its_tyres_forces_and_friction_ellipses() {
    let Some(tool) = rerun() else { return };
    let dir = tempfile::tempdir().unwrap();
    let car = root().join("cars/passenger_handling.toml");
    let scene = dir.path().join("turn.toml");
    std::fs::write(
        &scene,
        format!(
            "name = \"turn\"\n[model]\ntype = \"car\"\ncar = \"{}\"\nroad_friction = 0.8\n\
             [sim]\nduration_s = 2.0\ndt_s = 0.001\noutput_dt_s = 0.005\n[speed]\nspeed_kmh = 80\n\
             [steering]\ntype = \"step\"\nangle_deg = 25\nat_s = 0.5\nrise_s = 0.1\n\
             [[case]]\nname = \"turn\"\n",
            car.display()
        ),
    )
    .unwrap();
    let text = recorded(
        tool,
        dir.path(),
        &[
            "simulate",
            scene.to_str().unwrap(),
            "--rrd",
            "t.rrd",
            "--csv",
            "t.csv",
            "-q",
        ],
        "t.rrd",
    );
    let csv = dir.path().join("t.csv");
    let col = |s: &str| csv_column(&csv, "turn", "", s);
    let s = wishbone::output::rerun::handling::FORCE_SCALE_M_PER_N;
    let n_pts = wishbone::output::rerun::handling::ELLIPSE_POINTS as f64;
    // Exactly four of each per case.
    let st = stats(tool, &dir.path().join("t.rrd"));
    for what in ["force", "load", "ellipse", "tyre"] {
        let n = st
            .lines()
            .filter(|l| l.starts_with("/top/turn/") && l.contains(&format!("/{what}:")))
            .count();
        assert_eq!(n, 4, "{what}: {n} entities\n{st}");
    }
    for e in ["car", "car/body", "path"] {
        assert!(st.contains(&format!("/top/turn/{e}:")), "no /top/turn/{e}");
    }
    // The law's peaks, from the .tir apart from the program (MF 6.1's D_x, D_y).
    let k = tir_keys(&root().join("tires/205_60R15_mf61.tir"));
    let mu_road = 0.8;
    let peaks = |fz: f64, gamma: f64| {
        let fz0 = k["FNOMIN"] * k["LFZO"];
        let dfz = fz / fz0 - 1.0;
        let dpi = k["INFLPRES"] / k["NOMPRES"] - 1.0;
        let mux = (k["PDX1"] + k["PDX2"] * dfz)
            * (1.0 + k["PPX3"] * dpi + k["PPX4"] * dpi * dpi)
            * (1.0 - k["PDX3"] * gamma * gamma)
            * k["LMUX"]
            * mu_road;
        let muy = (k["PDY1"] + k["PDY2"] * dfz)
            * (1.0 + k["PPY3"] * dpi + k["PPY4"] * dpi * dpi)
            * (1.0 - k["PDY3"] * gamma.sin().powi(2))
            * k["LMUY"]
            * mu_road;
        (mux * fz, muy * fz)
    };
    let close = |a: f64, b: f64, what: &str| {
        assert!(
            (a - b).abs() <= 1e-5 * b.abs().max(1.0) + 2e-6,
            "{what}: drawn {a}, want {b}"
        );
    };
    let (yaw, steer) = (col("yaw_rad"), col("steer_deg"));
    let (x, y) = (col("x_m"), col("y_m"));
    for c in ["fl", "fr", "rl", "rr"] {
        let (fx, fy, fz) = (
            col(&format!("{c}_tire_fx_n")),
            col(&format!("{c}_tire_fy_n")),
            col(&format!("{c}_tire_force_n")),
        );
        let (px, py) = (
            col(&format!("{c}_peak_fx_n")),
            col(&format!("{c}_peak_fy_n")),
        );
        let camber = col(&format!("{c}_camber_deg"));
        let force = rows_of(&text, &format!("/top/turn/{c}/force"), "Arrows3D:vectors");
        let load = rows_of(&text, &format!("/top/turn/{c}/load"), "Arrows3D:vectors");
        let ellipse = rows_of(
            &text,
            &format!("/top/turn/{c}/ellipse"),
            "LineStrips3D:strips",
        );
        assert!(force.len() >= 200, "{c}: {} force rows", force.len());
        assert_eq!(force.len(), load.len());
        assert_eq!(force.len(), ellipse.len());
        let mut used: f64 = 0.0;
        for ((t, f), ((_, l), (_, e))) in force.iter().zip(load.iter().zip(&ellipse)) {
            let ms = (t * 1e3).round() as i64;
            let what = format!("{c} at {t} s");
            // Origin, then vector.
            assert_eq!(f[0], [0.0; 3], "{what}");
            close(f[1][0], fx[&ms] * s, &format!("{what} fx"));
            close(f[1][1], fy[&ms] * s, &format!("{what} fy"));
            close(f[1][2], 0.0, &format!("{what} f in the road plane"));
            close(
                f[1][0].hypot(f[1][1]),
                fx[&ms].hypot(fy[&ms]) * s,
                &format!("{what} arrow length"),
            );
            close(l[1][2], fz[&ms] * s, &format!("{what} load"));
            // The ellipse from +x counter-clockwise: its semi-axes from its first two points.
            let th = 2.0 * std::f64::consts::PI / n_pts;
            let (a, b) = (e[0][0] / s, e[1][1] / (s * th.sin()));
            close(e[1][0], a * s * th.cos(), &format!("{what} on the ellipse"));
            let (wx, wy) = peaks(fz[&ms], camber[&ms].to_radians());
            close(a, wx, &format!("{what} peak fx"));
            close(b, wy, &format!("{what} peak fy"));
            close(a, px[&ms], &format!("{what} recorded peak fx"));
            close(b, py[&ms], &format!("{what} recorded peak fy"));
            used = used.max((fx[&ms] / wx).hypot(fy[&ms] / wy));
        }
        eprintln!("{c}: largest use of the friction ellipse {used:.3}");
        // The turn uses a good part of the grip and stays inside the ellipse.
        assert!(
            used > 0.2 && used < 1.0,
            "{c}: largest use of the ellipse {used}"
        );
        // The tyre's heading: the yaw ∓ its toe; the front left's in the turn within a
        // degree of the yaw plus the road-wheel steer.
        for (t, q, _) in quaternions_of(&text, &format!("/top/turn/{c}")) {
            let ms = (t * 1e3).round() as i64;
            assert!(q[0].abs() < 1e-6 && q[1].abs() < 1e-6, "{c}: not about z");
            let psi = 2.0 * q[2].atan2(q[3]);
            if c == "fl" && t > 1.5 {
                let want = yaw[&ms] + steer[&ms].to_radians();
                assert!(
                    (psi - want).abs() < 1f64.to_radians(),
                    "{c} at {t}: {psi} vs {want}"
                );
            }
        }
    }
    // The car at the CSV's path and yaw (its centre of gravity starts at x = y = 0).
    let car_rows = quaternions_of(&text, "/top/turn/car");
    assert!(car_rows.len() >= 200);
    for (t, q, p) in &car_rows {
        let ms = (t * 1e3).round() as i64;
        close(2.0 * q[2].atan2(q[3]), yaw[&ms], &format!("yaw at {t}"));
        close(p[0], x[&ms], &format!("x at {t}"));
        close(p[1], y[&ms], &format!("y at {t}"));
    }
    let last = car_rows.last().unwrap();
    assert!(last.2[1] > 1.0, "a left turn: y {} m", last.2[1]);
    // The layout: the top view following the car, the handling plots.
    assert!(text.contains("[top view, following turn"), "no top view");
    assert!(
        text.contains("[top/turn/follow]") && text.contains("[world/turn/follow]"),
        "the top and three-quarter views do not follow the car"
    );
    // What the three-quarter view follows moves with the car: its box's first corner at the
    // car's centre less the half size.
    let follow = rows_of(&text, "/world/turn/follow", "Points3D:positions");
    assert!(follow.len() >= 200, "{} follow rows", follow.len());
    let h = wishbone::output::rerun::handling::FOLLOW_3D_HALF_M;
    for (t, p) in &follow {
        let ms = (t * 1e3).round() as i64;
        close(p[0][0], x[&ms] - h, &format!("follow x at {t}"));
        close(p[0][1], y[&ms] - h, &format!("follow y at {t}"));
    }
    for p in [
        "plots/steer_wheel_deg",
        "plots/steer_deg",
        "plots/yaw_rate_degps",
        "plots/lat_accel_mps2",
        "plots/sideslip_deg",
    ] {
        assert!(text.contains(&format!("[{p}]")), "no plot of {p}");
    }
    assert!(
        text.contains("[+ $origin/fl_slip_angle_deg/**, + $origin/fr_slip_angle_deg/**"),
        "no slip-angle plot"
    );
}
