//! A design study's outputs: the report an engineer reads (moved points, targets, limits,
//! ill-posed directions), the sensitivity table, and the before/after curves as records for
//! the CSV and the plot.

use crate::experiment::design::{interpolate, Goal, Outcome, SensitivityTable, Target};
use crate::kinematics::curves::CurveId;
use crate::record::Record;

/// A target drawn beside its curve: a name for the legend and its points (x mm of wheel or
/// rack travel, value in the curve's units).
#[derive(Debug, Clone, PartialEq)]
pub struct TargetLine {
    /// `target[0] (toe_deg value)`, with ` low` or ` high` for a band's edges.
    pub name: String,
    /// The entity suffix: `target_0`, `target_0_low` …
    pub key: String,
    pub points: Vec<(f64, f64)>,
}

/// Half the span of a local slope's line around its `at_mm`, mm.
pub const LOCAL_SLOPE_SPAN_MM: f64 = 10.0;

/// Target `i` of a study (`t`) as lines to draw over its curve: at the grid's abscissae `xs_mm`
/// (wheel travel, or rack travel for a rack target) inside the target's range, where the
/// search evaluates it — a value or a table at each point, a band's two edges, a least-squares
/// slope as the line of that slope through the moved curve's centroid there (`after`, the
/// curve on `xs_mm`, is what it is held to); a value at `at_mm` as its one point, a local
/// slope as a line through the moved curve at `at_mm` over ±[`LOCAL_SLOPE_SPAN_MM`].
pub fn target_lines(i: usize, t: &Target, xs_mm: &[f64], after: &[f64]) -> Vec<TargetLine> {
    let line = |suffix: &str, points: Vec<(f64, f64)>| TargetLine {
        name: format!(
            "{}{}",
            t.label,
            if suffix.is_empty() {
                String::new()
            } else {
                format!(" {suffix}")
            }
        ),
        key: format!(
            "target_{i}{}",
            if suffix.is_empty() {
                String::new()
            } else {
                format!("_{suffix}")
            }
        ),
        points,
    };
    let n = xs_mm.len().min(after.len());
    let (xs, ys) = (&xs_mm[..n], &after[..n]);
    if n == 0 {
        return Vec::new();
    }
    // A rack target's range is its whole rack grid; at_mm holds the wheel there.
    let (at, (lo, hi)) = match t.rack_mm {
        Some(_) => (None, (f64::NEG_INFINITY, f64::INFINITY)),
        None => (t.at_mm, t.range_mm),
    };
    let inside: Vec<usize> = (0..n)
        .filter(|&k| xs[k] >= lo - 1e-9 && xs[k] <= hi + 1e-9)
        .collect();
    let curve = |x: f64| {
        let tab: Vec<(f64, f64)> = xs.iter().copied().zip(ys.iter().copied()).collect();
        if tab.len() < 2 {
            ys[0]
        } else {
            interpolate(&tab, x)
        }
    };
    match (&t.goal, at) {
        (Goal::Value(v), Some(a)) => vec![line("", vec![(a, *v)])],
        (Goal::Value(v), None) => vec![line("", inside.iter().map(|&k| (xs[k], *v)).collect())],
        (Goal::Band(a, b), _) => vec![
            line("low", inside.iter().map(|&k| (xs[k], *a)).collect()),
            line("high", inside.iter().map(|&k| (xs[k], *b)).collect()),
        ],
        (Goal::Table(tab), _) => vec![line(
            "",
            inside
                .iter()
                .map(|&k| (xs[k], interpolate(tab, xs[k])))
                .collect(),
        )],
        (Goal::Slope(s), Some(a)) => {
            let (x0, x1) = (
                (a - LOCAL_SLOPE_SPAN_MM).max(xs[0]),
                (a + LOCAL_SLOPE_SPAN_MM).min(xs[n - 1]),
            );
            let y = curve(a);
            let mut pts: Vec<f64> = vec![x0];
            pts.extend(xs.iter().copied().filter(|&x| x > x0 && x < x1));
            pts.push(x1);
            vec![line(
                "",
                pts.iter().map(|&x| (x, y + s * (x - a))).collect(),
            )]
        }
        (Goal::Slope(s), None) => {
            if inside.is_empty() {
                return Vec::new();
            }
            let m = inside.len() as f64;
            let xm = inside.iter().map(|&k| xs[k]).sum::<f64>() / m;
            let ym = inside.iter().map(|&k| ys[k]).sum::<f64>() / m;
            vec![line(
                "",
                inside
                    .iter()
                    .map(|&k| (xs[k], ym + s * (xs[k] - xm)))
                    .collect(),
            )]
        }
    }
}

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
    out.push(if o.groups.iter().any(|g| g.rate.is_some()) {
        "  free groups (mm; a bushing rate: its factor on the design rate):".into()
    } else {
        "  free groups (mm):".into()
    });
    for g in &o.groups {
        let bound = g
            .at_bound
            .map(|b| format!("  at its {b} bound"))
            .unwrap_or_default();
        match &g.rate {
            None => out.push(format!(
                "    {:<28} {:+8.3} in [{:+.1}, {:+.1}]{bound}",
                g.name, g.moved_mm, g.bounds_mm.0, g.bounds_mm.1
            )),
            Some(r) => out.push(format!(
                "    {:<28} ×{:.4} in [×{:.3}, ×{:.3}]{}{bound}",
                g.name,
                r.factor,
                r.factor_bounds.0,
                r.factor_bounds.1,
                match (r.design_rate, r.rate) {
                    (Some(a), Some(b)) => format!(": {a:.4e} → {b:.4e} {}", r.unit),
                    _ => String::new(),
                }
            )),
        }
    }
    out.push(if o.targets.iter().any(|t| t.values.is_some()) {
        "  targets (worst error, curve units; per mm for slopes; a compliance gradient's own unit):"
            .into()
    } else {
        "  targets (worst error, curve units; per mm for slopes):".into()
    });
    for t in &o.targets {
        out.push(format!(
            "    {:<36} {} error {:.3e} (was {:.3e}), tolerance {:.1e}{}",
            t.target,
            if t.met { "met   " } else { "MISSED" },
            t.error,
            t.error_before,
            t.tolerance,
            match (&t.values_before, &t.values) {
                (Some(a), Some(b)) => {
                    let f = |v: &[f64]| {
                        v.iter()
                            .map(|x| format!("{x:.5}"))
                            .collect::<Vec<_>>()
                            .join(" ")
                    };
                    format!("; {} → {}", f(a), f(b))
                }
                _ => String::new(),
            }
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
    if t.curves.is_empty() {
        out.push(
            "no curve target: the sensitivity table is of the kinematic curves (a compliance target's gradients come from the K&C rig)".into(),
        );
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn target(goal: Goal, range_mm: (f64, f64), at_mm: Option<f64>) -> Target {
        Target {
            curve: CurveId::Toe,
            goal,
            range_mm,
            at_mm,
            rack_mm: None,
            weight: 1.0,
            tolerance: 0.01,
            label: "target[2] (toe_deg x)".into(),
        }
    }

    /// Each goal drawn where the search holds it: a value and a table at the grid points of
    /// the range, a band's two edges, a slope through the moved curve's centroid (or through
    /// its value at `at_mm`), a value at `at_mm` as one point.
    #[test]
    fn targets_are_drawn_where_they_are_held() {
        let xs = [-20.0, -10.0, 0.0, 10.0, 20.0];
        let after = [0.4, 0.1, 0.0, 0.3, 1.0];
        let v = target_lines(
            2,
            &target(Goal::Value(0.5), (-10.0, 10.0), None),
            &xs,
            &after,
        );
        assert_eq!(v.len(), 1);
        assert_eq!(v[0].key, "target_2");
        assert_eq!(v[0].points, vec![(-10.0, 0.5), (0.0, 0.5), (10.0, 0.5)]);
        let p = target_lines(
            0,
            &target(Goal::Value(0.5), (-20.0, 20.0), Some(5.0)),
            &xs,
            &after,
        );
        assert_eq!(p[0].points, vec![(5.0, 0.5)]);
        let b = target_lines(
            1,
            &target(Goal::Band(-0.1, 0.2), (-20.0, 20.0), None),
            &xs,
            &after,
        );
        assert_eq!(b.len(), 2);
        assert_eq!(
            (b[0].key.as_str(), b[1].key.as_str()),
            ("target_1_low", "target_1_high")
        );
        assert!(b[0].points.iter().all(|p| p.1 == -0.1) && b[1].points.iter().all(|p| p.1 == 0.2));
        assert_eq!(b[1].name, "target[2] (toe_deg x) high");
        let tab = Goal::Table(vec![(-30.0, -3.0), (30.0, 3.0)]);
        let t = target_lines(0, &target(tab, (0.0, 20.0), None), &xs, &after);
        assert_eq!(t[0].points, vec![(0.0, 0.0), (10.0, 1.0), (20.0, 2.0)]);
        // A least-squares slope of 0.05 per mm through (0, 0.36), the centroid of the five.
        let s = target_lines(
            0,
            &target(Goal::Slope(0.05), (-20.0, 20.0), None),
            &xs,
            &after,
        );
        let ym = after.iter().sum::<f64>() / 5.0;
        for (x, y) in &s[0].points {
            assert!((y - (ym + 0.05 * x)).abs() < 1e-12, "{x} {y}");
        }
        // A local slope at 15 mm: through the curve's 0.65 there, from 5 to 20 mm.
        let l = target_lines(
            0,
            &target(Goal::Slope(0.1), (-20.0, 20.0), Some(15.0)),
            &xs,
            &after,
        );
        assert_eq!(l[0].points.first().unwrap().0, 5.0);
        assert_eq!(l[0].points.last().unwrap().0, 20.0);
        let at15 = l[0]
            .points
            .iter()
            .map(|p| p.1 - 0.1 * (p.0 - 15.0))
            .collect::<Vec<_>>();
        assert!(at15.iter().all(|y| (y - 0.65).abs() < 1e-12), "{at15:?}");
    }
}
