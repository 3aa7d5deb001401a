//! What `compare` reports: the multibody against its equivalent lumped model (the 2-DOF of a
//! corner, the 7-DOF of a car) as text and as JSON.

use std::fmt::Write as _;

use serde_json::{json, Map, Value};

use crate::experiment::{compare, simulate};

/// The corner's metrics shown side by side.
pub const KEYS: [&str; 6] = [
    "peak_body_az_mps2",
    "rms_body_az_mps2",
    "peak_susp_defl_m",
    "settling_time_s",
    "mode1_freq_hz",
    "mode2_freq_hz",
];

/// The car's metrics shown side by side.
pub const CAR_KEYS: [&str; 7] = [
    "peak_roll_rad",
    "peak_pitch_rad",
    "rms_roll_acc_radps2",
    "rms_pitch_acc_radps2",
    "peak_fl_susp_defl_m",
    "peak_rl_susp_defl_m",
    "rms_dyn_fl_tire_force_n",
];

/// The corner's comparison as text: each case's equivalent 2-DOF, the NRMSE and both models'
/// metrics side by side.
pub fn report(scene: &str, cmp: &[compare::CaseComparison]) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{scene}: multibody against the equivalent 2-DOF of each case"
    );
    for c in cmp {
        let eq = &c.equivalent;
        let _ = writeln!(
            o,
            "\ncase {}: equivalent 2-DOF from the URDF: m_s {:.2} kg, m_u {:.2} kg (coupling {:.2} kg), k_eq {:.1} N/m (k·MR² {:.1} with the preload, gravity and tyre-load terms), c_eq {:.2} N·s/m, k_t {:.1} N/m, c_t {:.2} N·s/m, motion ratio {:.4}",
            c.multibody.record.case,
            eq.sprung_mass_kg,
            eq.unsprung_mass_kg,
            eq.coupling_mass_kg,
            eq.effective_wheel_rate_n_per_m,
            eq.wheel_rate_n_per_m,
            eq.wheel_damping_ns_per_m,
            eq.tire_n_per_m,
            eq.tire_damping_ns_per_m,
            eq.motion_ratio
        );
        for n in &eq.notes {
            let _ = writeln!(o, "  2-DOF: {n}");
        }
        let _ = writeln!(
            o,
            "NRMSE body_az {:.2} %, body_z {:.2} %; largest body-acceleration gap {:.4} m/s² at t = {:.3} s",
            100.0 * c.nrmse_body_az,
            100.0 * c.nrmse_body_z,
            c.worst_gap_mps2,
            c.worst_time_s
        );
        o.push_str(&side_by_side(
            &KEYS,
            [&c.multibody, &c.quarter_car],
            ["multibody", "quarter_car"],
        ));
    }
    o
}

/// The corner's comparison as JSON: per case its equivalent, the NRMSE and both models'
/// metrics (`equivalent` at the top too when every case has the same one).
pub fn json(cmp: &[compare::CaseComparison]) -> Value {
    let mut top = Map::new();
    let eqs: Vec<Value> = cmp
        .iter()
        .map(|c| serde_json::to_value(&c.equivalent).unwrap_or_default())
        .collect();
    if eqs.windows(2).all(|w| w[0] == w[1]) {
        if let Some(e) = eqs.first() {
            top.insert("equivalent".into(), e.clone());
        }
    }
    for (c, eq) in cmp.iter().zip(eqs) {
        top.insert(
            c.multibody.record.case.clone(),
            json!({
                "equivalent": eq,
                "nrmse_body_az": c.nrmse_body_az,
                "nrmse_body_z": c.nrmse_body_z,
                "worst_gap_time_s": c.worst_time_s,
                "worst_gap_body_az_mps2": c.worst_gap_mps2,
                "multibody": metrics(&c.multibody),
                "quarter_car": metrics(&c.quarter_car),
            }),
        );
    }
    top.into()
}

/// The car's comparison as text: each case's 7-DOF derived from the car, the gaps per signal
/// with their likely causes, and both models' metrics side by side.
pub fn car_report(scene: &str, cmp: &[compare::CarComparison]) -> String {
    let mut o = String::new();
    let _ = writeln!(
        o,
        "{scene}: the multibody car against the 7-DOF derived from it"
    );
    for c in cmp {
        let f = &c.equivalent.full_car;
        let _ = writeln!(
            o,
            "\ncase {}: 7-DOF from the car: sprung {:.1} kg (of {:.1}), I_xx {:.1}, I_yy {:.1} kg·m², a {:.4} m, b {:.4} m, h {:.4} m, tracks {:.4}/{:.4} m; per wheel front/rear: k {:.0}/{:.0} N/m, c {:.0}/{:.0} N·s/m, m_u {:.2}/{:.2} kg, k_t {:.0}/{:.0} N/m; anti-roll {:.0}/{:.0} N·m/rad",
            c.multibody.record.case,
            f.body_mass_kg,
            c.equivalent.total_mass_kg,
            f.roll_inertia_kgm2,
            f.pitch_inertia_kgm2,
            f.front_axle_m,
            f.rear_axle_m,
            f.cg_height_m,
            f.front_track_m,
            f.rear_track_m,
            f.front_spring_n_per_m,
            f.rear_spring_n_per_m,
            f.front_damper_ns_per_m,
            f.rear_damper_ns_per_m,
            f.front_unsprung_mass_kg,
            f.rear_unsprung_mass_kg,
            f.front_tire_n_per_m,
            f.rear_tire_n_per_m,
            f.front_antiroll_nm_per_rad,
            f.rear_antiroll_nm_per_rad,
        );
        for n in &c.equivalent.notes {
            let _ = writeln!(o, "  7-DOF: {n}");
        }
        let rows: Vec<(String, Vec<Option<f64>>)> = c
            .gaps
            .iter()
            .map(|g| {
                (
                    g.signal.clone(),
                    vec![
                        Some(100.0 * g.nrmse),
                        Some(g.worst_gap),
                        Some(g.worst_time_s),
                    ],
                )
            })
            .collect();
        o.push_str(&super::table::render(
            &["NRMSE %".into(), "largest gap".into(), "at (s)".into()],
            &rows,
        ));
        for (i, cause) in c.causes.iter().enumerate() {
            let _ = writeln!(o, "  cause {}: {cause}", i + 1);
        }
        o.push_str(&side_by_side(
            &CAR_KEYS,
            [&c.multibody, &c.full_car],
            ["multibody car", "7-DOF"],
        ));
    }
    o
}

/// The car's comparison as JSON: per case the 7-DOF, the gaps, their causes and both models'
/// metrics.
pub fn car_json(cmp: &[compare::CarComparison]) -> Value {
    let mut top = Map::new();
    for c in cmp {
        top.insert(
            c.multibody.record.case.clone(),
            json!({
                "equivalent": c.equivalent,
                "signals": c.gaps,
                "causes": c.causes,
                "multibody": metrics(&c.multibody),
                "full_car": metrics(&c.full_car),
            }),
        );
    }
    top.into()
}

/// The two models' metrics `keys` as a table, one column per model.
pub fn side_by_side(keys: &[&str], runs: [&simulate::CaseResult; 2], names: [&str; 2]) -> String {
    let rows: Vec<(String, Vec<Option<f64>>)> = keys
        .iter()
        .map(|k| {
            (
                k.to_string(),
                runs.iter()
                    .map(|r| crate::metrics::evaluate(k, &r.record, &r.ctx))
                    .collect(),
            )
        })
        .collect();
    super::table::render(&[names[0].into(), names[1].into()], &rows)
}

/// A run's standard metrics as a JSON object (null where a metric does not apply).
pub fn metrics(r: &simulate::CaseResult) -> Value {
    let m: Map<String, Value> = r
        .metrics
        .iter()
        .map(|(k, v)| (k.clone(), v.map_or(Value::Null, |x| json!(x))))
        .collect();
    m.into()
}
