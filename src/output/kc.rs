//! What the K&C rig reports ([`crate::experiment::kc`]): the table an engineer reads, the tidy
//! CSV, and the records its PNG report page draws.

use crate::experiment::kc::{Gradients, Report, WheelState};
use crate::record::Record;

/// The report's lines: per wheel its kinematic and compliance gradients (with the linear
/// elastokinematics beside the statics), per axle its roll gradients.
pub fn lines(r: &Report) -> Vec<String> {
    let mut out = vec![format!(
        "{} ({}, {} bushings): K&C rig, chassis held; {} equilibria in {:.2} s",
        r.name, r.kind, r.bushings, r.solves, r.seconds
    )];
    out.push("  ISO 8855 / SAE J670: steer + left, toe + in, camber + top out, recession + rearward; loads on the tyre: lateral +y, braking rearward at the patch, traction forward at the wheel centre, aligning +z".into());
    for w in &r.wheels {
        out.push(format!(
            "  {} ({} side): static load {:.1} N, toe {:+.4} deg, camber {:+.4} deg",
            w.name,
            if w.right { "right" } else { "left" },
            w.static_load_n,
            w.static_toe_deg,
            w.static_camber_deg
        ));
        out.push(format!(
            "    bump steer {:+.3} deg/m (toe {:+.3}; rigid linkage {:+.3}), bump camber {:+.3} deg/m (rigid {:+.3}), wheel rate {:.1} N/mm",
            w.bump_steer_deg_per_m,
            w.bump_toe_deg_per_m,
            w.rigid_bump_toe_deg_per_m,
            w.bump_camber_deg_per_m,
            w.rigid_bump_camber_deg_per_m,
            w.wheel_rate_n_per_m * 1e-3
        ));
        out.push(format!(
            "    {:<32} {:>12} {:>12}",
            "compliance at static", "statics", "linear"
        ));
        for ((name, a), (_, b)) in w.compliance.named().iter().zip(w.linear.named()) {
            out.push(format!("    {name:<32} {a:>12.5} {b:>12.5}"));
        }
    }
    for a in &r.axles {
        out.push(format!(
            "  {} axle (track {:.3} m): ride rate {:.2} N/mm per wheel, roll stiffness {:.1} N·m/deg; roll steer L {:+.4} R {:+.4} deg/deg, roll camber (to the ground) L {:+.4} R {:+.4} deg/deg",
            a.name,
            a.track_m,
            a.ride_rate_n_per_mm,
            a.roll_stiffness_nm_per_deg,
            a.roll_steer_deg_per_deg[0],
            a.roll_steer_deg_per_deg[1],
            a.roll_camber_deg_per_deg[0],
            a.roll_camber_deg_per_deg[1]
        ));
        if let (Some(first), Some(last)) = (a.roll_sweep.first(), a.roll_sweep.last()) {
            let rc = |p: &crate::experiment::kc::RollPoint| {
                p.roll_centre_z_m
                    .map_or("none".to_string(), |z| format!("{:.1} mm", z * 1e3))
            };
            let mid = &a.roll_sweep[a.roll_sweep.len() / 2];
            out.push(format!(
                "    roll centre height {} at {:+.1} deg, {} at 0, {} at {:+.1} deg",
                rc(first),
                first.roll_deg,
                rc(mid),
                rc(last),
                last.roll_deg
            ));
        }
    }
    out
}

const STATE_COLUMNS: [&str; 7] = [
    "steer_deg",
    "toe_deg",
    "camber_deg",
    "dx_m",
    "dy_m",
    "contact_dy_m",
    "pad_n",
];

fn state_values(s: &WheelState) -> [f64; 7] {
    [
        s.steer_deg,
        s.toe_deg,
        s.camber_deg,
        s.dx_m,
        s.dy_m,
        s.contact_dy_m,
        s.pad_n,
    ]
}

/// The tidy CSV: one row per wheel, test, travel and quantity (`wheel`, `test`, `travel_m`,
/// `quantity`, `value`, SI units in the quantity's name). Tests: `kinematics` (with the
/// bushings), `rigid` (the linkage without them), `compliance` (the gradients along the
/// travel), `static` (the statics' and the linear gradients at the static position: tests
/// `compliance_static`, `linear_static`), and per axle `roll` (body roll in `travel_m`'s place,
/// rad).
pub fn csv(r: &Report) -> (Vec<String>, Vec<Vec<String>>) {
    let head = ["wheel", "test", "travel_m", "quantity", "value"]
        .map(String::from)
        .to_vec();
    let mut rows = Vec::new();
    let mut row = |w: &str, t: &str, x: f64, q: &str, v: f64| {
        rows.push(vec![
            w.to_string(),
            t.to_string(),
            crate::output::fmt_num(x, 9),
            q.to_string(),
            crate::output::fmt_num(v, 9),
        ])
    };
    for w in &r.wheels {
        for (test, sweep) in [("kinematics", &w.sweep), ("rigid", &w.rigid_sweep)] {
            for s in sweep {
                for (q, v) in STATE_COLUMNS.iter().zip(state_values(s)) {
                    row(&w.name, test, s.travel_m, q, v);
                }
            }
        }
        let grad_rows =
            |row: &mut dyn FnMut(&str, &str, f64, &str, f64), t: &str, g: &Gradients| {
                for (q, v) in g.named() {
                    row(&w.name, t, g.travel_m, q, v);
                }
            };
        for g in &w.compliance_sweep {
            grad_rows(&mut row, "compliance", g);
        }
        grad_rows(&mut row, "compliance_static", &w.compliance);
        grad_rows(&mut row, "linear_static", &w.linear);
        for (q, v) in [
            ("bump_steer_deg_per_m", w.bump_steer_deg_per_m),
            ("bump_toe_deg_per_m", w.bump_toe_deg_per_m),
            ("bump_camber_deg_per_m", w.bump_camber_deg_per_m),
            ("wheel_rate_n_per_m", w.wheel_rate_n_per_m),
            ("rigid_bump_toe_deg_per_m", w.rigid_bump_toe_deg_per_m),
            ("rigid_bump_camber_deg_per_m", w.rigid_bump_camber_deg_per_m),
            ("static_load_n", w.static_load_n),
        ] {
            row(&w.name, "static", 0.0, q, v);
        }
    }
    for a in &r.axles {
        for p in &a.roll_sweep {
            let rad = p.roll_deg.to_radians();
            for (q, v) in [
                ("left_steer_deg", Some(p.left_steer_deg)),
                ("right_steer_deg", Some(p.right_steer_deg)),
                ("left_camber_ground_deg", Some(p.left_camber_ground_deg)),
                ("right_camber_ground_deg", Some(p.right_camber_ground_deg)),
                ("roll_moment_nm", Some(p.roll_moment_nm)),
                ("roll_centre_y_m", p.roll_centre_y_m),
                ("roll_centre_z_m", p.roll_centre_z_m),
            ] {
                if let Some(v) = v {
                    row(&a.name, "roll", rad, q, v);
                }
            }
        }
    }
    (head, rows)
}

/// The records the report page draws against wheel travel (in a record's `time` column): per
/// wheel the sweep with bushings (case = wheel name), the rigid linkage's (model `rigid`), and
/// the compliance gradients along the travel.
pub fn records(r: &Report) -> Vec<Record> {
    let mut out = Vec::new();
    for w in &r.wheels {
        for (model, sweep) in [("bushed", &w.sweep), ("rigid", &w.rigid_sweep)] {
            let mut rec = Record::new(
                &w.name,
                model,
                STATE_COLUMNS.iter().map(|s| s.to_string()).collect(),
            );
            for s in sweep {
                rec.push(s.travel_m, &state_values(s));
            }
            out.push(rec);
        }
        if !w.compliance_sweep.is_empty() {
            let names: Vec<String> = w
                .compliance
                .named()
                .iter()
                .map(|(n, _)| n.to_string())
                .collect();
            let mut rec = Record::new(&w.name, "bushed", names);
            for g in &w.compliance_sweep {
                let v: Vec<f64> = g.named().iter().map(|(_, v)| *v).collect();
                rec.push(g.travel_m, &v);
            }
            out.push(rec);
        }
    }
    out
}

/// The signals of the report page, in its panels' order.
pub const PAGE: [&str; 8] = [
    "toe_deg",
    "camber_deg",
    "lateral_toe_deg_per_kn",
    "lateral_camber_deg_per_kn",
    "lateral_stiffness_n_per_mm",
    "braking_recession_mm_per_kn",
    "braking_toe_deg_per_kn",
    "aligning_toe_deg_per_knm",
];
