//! A design study's outputs: the report an engineer reads (moved points, targets, limits,
//! ill-posed directions), the sensitivity table, and the before/after curves as records for
//! the CSV and the plot.

use crate::experiment::design::{Outcome, SensitivityTable};
use crate::kinematics::curves::CurveId;
use crate::record::Record;

/// The report's lines.
pub fn report(o: &Outcome, urdf: &str) -> Vec<String> {
    let mut out = vec![format!(
        "{urdf}: {} ({} start(s){}, {} iterations, {} evaluations; cost {:.3e} → {:.3e})",
        if o.feasible {
            "every target met within its tolerance"
        } else {
            "INFEASIBLE: the targets cannot all be met within the bounds and limits"
        },
        o.starts_run,
        if o.ga_evaluations > 0 {
            format!(" and the GA's {} evaluations", o.ga_evaluations)
        } else {
            String::new()
        },
        o.iterations,
        o.evaluations,
        o.cost_before,
        o.cost
    )];
    out.push("  moved hardpoints (mm, world at design):".into());
    if o.points.is_empty() {
        out.push("    none".into());
    }
    for p in &o.points {
        out.push(format!(
            "    {:<9} {:+8.3} {:+8.3} {:+8.3}   now at ({:.2}, {:.2}, {:.2})",
            p.point,
            p.moved_mm[0],
            p.moved_mm[1],
            p.moved_mm[2],
            p.to_m[0] * 1e3,
            p.to_m[1] * 1e3,
            p.to_m[2] * 1e3
        ));
    }
    out.push("  free groups (mm):".into());
    for g in &o.groups {
        let bound = g
            .at_bound
            .map(|b| format!("  at its {b} bound"))
            .unwrap_or_default();
        out.push(format!(
            "    {:<28} {:+8.3} in [{:+.1}, {:+.1}]{bound}",
            g.name, g.moved_mm, g.bounds_mm.0, g.bounds_mm.1
        ));
    }
    out.push("  targets (worst error, curve units; per mm for slopes):".into());
    for t in &o.targets {
        out.push(format!(
            "    {:<36} {} error {:.3e} (was {:.3e}), tolerance {:.1e}",
            t.target,
            if t.met { "met   " } else { "MISSED" },
            t.error,
            t.error_before,
            t.tolerance
        ));
    }
    if !o.limits.is_empty() {
        out.push("  limits:".into());
        for l in &o.limits {
            let state = if l.excess > 0.01 {
                format!("VIOLATED by {:.3}", l.excess)
            } else if l.binding {
                "binding".to_string()
            } else {
                format!("{:.3} to spare", -l.excess)
            };
            out.push(format!("    {:<30} {:9.3}  {state}", l.limit, l.value));
        }
    }
    for t in o.targets.iter().filter(|t| !t.met) {
        out.push(format!(
            "  binding: {} is held by {}",
            t.target,
            if t.held_by.is_empty() {
                "no bound or limit: the free groups cannot shape the curve this way (too few of them, or a local minimum)".to_string()
            } else {
                t.held_by.join("; ")
            }
        ));
    }
    if o.limits.iter().any(|l| l.excess > 0.01) {
        out.push("  binding: a limit is violated at the best answer found".into());
    }
    for d in &o.ill_posed {
        let dir: Vec<String> = d
            .direction
            .iter()
            .map(|(n, c)| {
                if *c == 0.0 {
                    n.clone()
                } else {
                    format!("{c:+.3}·{n}")
                }
            })
            .collect();
        out.push(format!(
            "  ill-posed: the targets do not see {} (singular value {:.1e} of the largest)",
            dir.join(" "),
            d.ratio
        ));
    }
    out
}

/// The sensitivity table's lines: one block per curve, one row per coordinate.
pub fn sensitivity(t: &SensitivityTable) -> Vec<String> {
    let mut out = Vec::new();
    for (ci, c) in t.curves.iter().enumerate() {
        let unit = if c.ends_with("_deg") { "deg" } else { "mm" };
        let scale = if unit == "mm" { 1e3 } else { 1.0 };
        out.push(format!(
            "{c}: change per +1 mm of each coordinate ({unit}; slope in {unit}/mm over {:+.0} to {:+.0} mm)",
            t.travel_mm[0], t.travel_mm[2]
        ));
        out.push(format!(
            "  {:<11} {:>12} {:>12} {:>12} {:>12}",
            "coordinate",
            format!("at {:+.0} mm", t.travel_mm[0]),
            format!("at {:+.0} mm", t.travel_mm[1]),
            format!("at {:+.0} mm", t.travel_mm[2]),
            "slope"
        ));
        // Below 1e-9 per mm is the differences' rounding (a curve the design fixes, such as
        // toe at design travel): printed as 0.
        let clean = |x: f64| if x.abs() < 1e-9 { 0.0 } else { x };
        for (name, per) in &t.rows {
            let v = per[ci].map(clean);
            let f = |x: f64| super::fmt_num(x * scale, 4);
            out.push(format!(
                "  {:<11} {:>12} {:>12} {:>12} {:>12}",
                name,
                f(v[0]),
                f(v[1]),
                f(v[2]),
                f(v[3])
            ));
        }
    }
    out
}

/// The curves before and after as records on the travel axis (m).
pub fn records(o: &Outcome) -> (Record, Record) {
    let names: Vec<String> = CurveId::ALL.iter().map(|c| c.name().to_string()).collect();
    let rec = |case: &str, rows: &[[f64; 10]]| {
        let mut r = Record::new(case, "kinematics", names.clone());
        for (t, v) in o.travel_m.iter().zip(rows) {
            r.push(*t, v);
        }
        r
    };
    (rec("before", &o.before), rec("after", &o.after))
}

/// The curves as a tidy table: case (before, after), travel_m, then every curve.
pub fn table(o: &Outcome) -> (Vec<String>, Vec<Vec<String>>) {
    let mut header = vec!["case".to_string(), "travel_m".to_string()];
    header.extend(CurveId::ALL.iter().map(|c| c.name().to_string()));
    let mut rows = Vec::new();
    for (case, curves) in [("before", &o.before), ("after", &o.after)] {
        for (t, v) in o.travel_m.iter().zip(curves.iter()) {
            let mut row = vec![case.to_string(), format!("{t}")];
            row.extend(v.iter().map(|x| format!("{x}")));
            rows.push(row);
        }
    }
    (header, rows)
}
