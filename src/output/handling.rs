//! What `compare` reports for a car that handles: its bicycle models' parameters, the NRMSE of
//! yaw rate, lateral acceleration and sideslip (and roll) against each, the handling metrics
//! side by side and, for steady-state circles, the understeer budget.

use std::fmt::Write as _;

use serde_json::{json, Value};

use crate::experiment::handling::HandlingComparison;

/// The comparison as text.
pub fn report(scene: &str, cmp: &[HandlingComparison]) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{scene}: the car against its single-track models (on the car's steering and speed)"
    );
    for c in cmp {
        let b = &c.bicycle;
        let g = &c.geometry;
        let _ = writeln!(
            o,
            "\ncase {}: bicycle from the car: m {:.1} kg, I_z {:.1} kg·m², a {:.4} m, b {:.4} m, C_f {:.0} N/rad, C_r {:.0} N/rad (static loads {:.0}/{:.0} N a wheel), σ {:.3}/{:.3} m, ratio {:.1}: understeer gradient m/L·(b/C_f − a/C_r) {:.3} deg/g",
            c.car.record.case,
            b.mass_kg,
            b.yaw_inertia_kgm2,
            b.front_axle_m,
            b.rear_axle_m,
            b.front_cornering_n_per_rad,
            b.rear_cornering_n_per_rad,
            g.front_wheel_load_n,
            g.rear_wheel_load_n,
            b.front_relaxation_m,
            b.rear_relaxation_m,
            b.steering_ratio,
            b.understeer_gradient().to_degrees() * 9.80665
        );
        let _ = writeln!(
            o,
            "  with roll: sprung {:.1} kg, {:.4} m over the roll axis, I_x {:.1} kg·m², roll stiffness {:.0} N·m/rad, damping {:.0} N·m·s/rad; roll steer {:+.4}/{:+.4} rad/rad, inclination per roll {:.3}/{:.3} (front/rear)",
            g.sprung_mass_kg,
            g.roll_arm_m,
            g.roll_inertia_kgm2,
            g.roll_stiffness_nm_per_rad,
            g.roll_damping_nms_per_rad,
            g.front_roll_steer,
            g.rear_roll_steer,
            g.front_roll_inclination,
            g.rear_roll_inclination
        );
        for (name, gaps) in [
            ("bicycle", &c.gaps_plain),
            ("bicycle with roll", &c.gaps_roll),
        ] {
            let s: Vec<String> = gaps
                .iter()
                .map(|g| format!("{} {:.2} %", g.signal, 100.0 * g.nrmse))
                .collect();
            let _ = writeln!(o, "  NRMSE against the {name}: {}", s.join(", "));
        }
        if let Some(u) = &c.budget {
            let _ = writeln!(
                o,
                "  understeer gradient: car {:.3} deg/g = bicycle {:.3} + aligning moments (pneumatic trails {:.1}/{:.1} mm) {:+.3} + roll steer {:+.3} + roll camber thrust {:+.3} + load transfer (tyre load sensitivity, nonlinearity, offsets) {:+.3} + static toe with load transfer {:+.3} + static camber with load transfer {:+.3} + compliance steer {:+.3} + compliance camber {:+.3} + unexplained {:+.3} (the car's roll gradient {:.2} deg/g)",
                u.car,
                u.bicycle,
                1e3 * u.pneumatic_trail_m[0],
                1e3 * u.pneumatic_trail_m[1],
                u.aligning_moment,
                u.roll_steer,
                u.camber_thrust,
                u.load_transfer,
                u.static_toe,
                u.static_camber,
                u.compliance_steer,
                u.compliance_camber,
                u.residual,
                u.roll_gradient_deg_per_g
            );
            if let Some([f, r]) = u.compliance_kc {
                let _ = writeln!(
                    o,
                    "    compliance at the static load (K&C rig, front/rear): steer {:+.4}/{:+.4} deg/kN of lateral force, {:+.4}/{:+.4} deg/kN·m of aligning moment; inclination {:+.4}/{:+.4} deg/kN",
                    f[0], r[0], f[1], r[1], f[2], r[2]
                );
            }
        }
        let keys = crate::metrics::handling::METRICS;
        for k in keys {
            let vals: Vec<Option<f64>> = [&c.car, &c.plain, &c.with_roll]
                .iter()
                .map(|r| crate::metrics::handling::evaluate(k, &r.record))
                .collect();
            if vals[0].is_some() {
                let f = |v: Option<f64>| v.map_or("—".to_string(), |v| format!("{v:.4}"));
                let _ = writeln!(
                    o,
                    "  {k}: car {}, bicycle {}, with roll {}",
                    f(vals[0]),
                    f(vals[1]),
                    f(vals[2])
                );
            }
        }
    }
    o
}

/// The comparison as JSON: per case its bicycle, the gaps, the budget and the metrics.
pub fn json(cmp: &[HandlingComparison]) -> Value {
    let cases: Vec<Value> = cmp
        .iter()
        .map(|c| {
            let metrics = |r: &crate::experiment::simulate::CaseResult| -> Value {
                crate::metrics::handling::METRICS
                    .iter()
                    .filter_map(|k| {
                        crate::metrics::handling::evaluate(k, &r.record)
                            .map(|v| (k.to_string(), json!(v)))
                    })
                    .collect::<serde_json::Map<String, Value>>()
                    .into()
            };
            json!({
                "case": c.car.record.case,
                "bicycle": c.bicycle,
                "geometry": c.geometry,
                "nrmse_bicycle": c.gaps_plain,
                "nrmse_bicycle_roll": c.gaps_roll,
                "understeer_budget": c.budget,
                "metrics_car": metrics(&c.car),
                "metrics_bicycle": metrics(&c.plain),
                "metrics_bicycle_roll": metrics(&c.with_roll),
            })
        })
        .collect();
    json!({ "cases": cases })
}
