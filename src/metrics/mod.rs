//! Metrics of a recorded case. A metric is named `<statistic>_<signal>` (e.g.
//! `rms_body_az_mps2`, `peak_susp_defl_m`) or is one of the step-response and modal metrics
//! below. Units are those of the signal (VDV: m/s^1.75 for an acceleration in m/s²).
//!
//! Statistics: `rms`, `peak` (largest |x|), `max`, `min`, `mean`, `final`, `p2p`,
//! `rms_dyn` (RMS of x − x(0): the dynamic part of a force with static preload),
//! `wk_rms` (ISO 2631-1 Wk-weighted RMS), `vdv` (fourth-power vibration dose value of the Wk-weighted
//! signal). Step response of `body_z_m` to a road step of height h at t0: `overshoot_pct`,
//! `rise_time_s` (10–90 %), `settling_time_s` (last exit from the ±2 % band, after t0),
//! `steady_state_error_m` (|z(end) − h|). Modes of a linear plant: `mode<k>_freq_hz`,
//! `mode<k>_damping_ratio` (k from 1, ascending frequency).

pub mod handling;
pub mod iso2631;

use std::collections::BTreeMap;

use crate::plant::Mode;
use crate::record::Record;

/// What a metric needs to know beyond the record.
#[derive(Debug, Clone, Default)]
pub struct Context {
    /// Road step (t0 s, height m) when the road is one.
    pub step: Option<(f64, f64)>,
    pub modes: Vec<Mode>,
}

const STATS: [&str; 10] = [
    "rms_dyn", "wk_rms", "vdv", "rms", "peak", "max", "min", "mean", "final", "p2p",
];

/// The largest |value| of every signal whose name ends with `suffix` (each corner's
/// `…susp_defl_m` of a half or full car, say); `None` when the record has no such signal.
pub fn peak_over_corners(rec: &Record, suffix: &str) -> Option<f64> {
    rec.names
        .iter()
        .zip(&rec.columns)
        .filter(|(n, _)| n.ends_with(suffix))
        .map(|(_, c)| c.iter().fold(0.0f64, |m, v| m.max(v.abs())))
        .reduce(f64::max)
}

/// Whether `name` is a metric the record can be asked for (the signal must exist).
pub fn is_known(name: &str, signals: &[String]) -> bool {
    check_name(name, signals).is_ok()
}

/// `Ok` when `name` is a metric of a record with these signals; otherwise why not, naming
/// the valid statistics or signals (one line).
pub fn check_name(name: &str, signals: &[String]) -> std::result::Result<(), String> {
    if is_known_name(name, signals) {
        return Ok(());
    }
    let step = STEP_METRICS.join(", ");
    match split_stat(name) {
        Some((_, sig)) => Err(format!(
            "unknown metric '{name}': '{sig}' is not a signal here; its signals: {}",
            signals.join(", ")
        )),
        None if handling::METRICS.contains(&name) => Err(format!(
            "'{name}' is a handling metric: it needs a car whose tyres grip in the road's plane (signals {})",
            handling::SIGNALS.join(", ")
        )),
        None => Err(format!(
            "unknown metric '{name}'; a metric is <statistic>_<signal> with a statistic of {}, or one of {step}, {}, mode<k>_freq_hz, mode<k>_damping_ratio",
            STATS.join(", "),
            handling::METRICS.join(", ")
        )),
    }
}

const STEP_METRICS: [&str; 4] = [
    "overshoot_pct",
    "rise_time_s",
    "settling_time_s",
    "steady_state_error_m",
];

fn is_known_name(name: &str, signals: &[String]) -> bool {
    if STEP_METRICS.contains(&name) {
        return true;
    }
    if handling::METRICS.contains(&name) {
        return handling::SIGNALS
            .iter()
            .all(|s| signals.iter().any(|n| n == s));
    }
    if let Some(rest) = name.strip_prefix("mode") {
        let (k, tail) = rest.split_at(rest.find('_').unwrap_or(rest.len()));
        return k.parse::<usize>().is_ok_and(|k| k >= 1)
            && (tail == "_freq_hz" || tail == "_damping_ratio");
    }
    split_stat(name).is_some_and(|(_, sig)| signals.iter().any(|s| s == sig))
}

fn split_stat(name: &str) -> Option<(&'static str, &str)> {
    STATS.iter().find_map(|s| {
        name.strip_prefix(s)
            .and_then(|r| r.strip_prefix('_'))
            .map(|sig| (*s, sig))
    })
}

/// RMS of x − reference over the reference's peak-to-peak (NRMSE, a fraction), over the
/// samples both have.
pub fn nrmse(reference: &[f64], x: &[f64]) -> f64 {
    rms_diff(reference, x) / (peak_to_peak(reference)).max(1e-300)
}

/// RMS of x − reference over the reference's standard deviation: the stricter NRMSE for a
/// short event in a quiet record (a bump's tyre force).
pub fn nrmse_std(reference: &[f64], x: &[f64]) -> f64 {
    let n = reference.len().max(1) as f64;
    let mean = reference.iter().sum::<f64>() / n;
    let std = (reference
        .iter()
        .map(|v| (v - mean) * (v - mean))
        .sum::<f64>()
        / n)
        .sqrt();
    rms_diff(reference, x) / std.max(1e-300)
}

fn rms_diff(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len()).max(1) as f64;
    (a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum::<f64>() / n).sqrt()
}

fn peak_to_peak(x: &[f64]) -> f64 {
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    hi - lo
}

fn rms(x: &[f64]) -> f64 {
    (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt()
}

/// Evaluate one metric; `None` when it does not apply (e.g. no road step, mode missing).
pub fn evaluate(name: &str, rec: &Record, ctx: &Context) -> Option<f64> {
    match name {
        "overshoot_pct" | "rise_time_s" | "settling_time_s" | "steady_state_error_m" => {
            let (t0, h) = ctx.step?;
            let z = rec.get("body_z_m")?;
            return step_metric(name, &rec.time, z, t0, h);
        }
        _ => {}
    }
    if handling::METRICS.contains(&name) {
        return handling::evaluate(name, rec);
    }
    if let Some(rest) = name.strip_prefix("mode") {
        let i = rest.find('_')?;
        let k: usize = rest[..i].parse().ok()?;
        let m = ctx.modes.get(k.checked_sub(1)?)?;
        return match &rest[i..] {
            "_freq_hz" => Some(m.freq_hz),
            "_damping_ratio" => Some(m.damping_ratio),
            _ => None,
        };
    }
    let (stat, sig) = split_stat(name)?;
    let x = rec.get(sig)?;
    if x.is_empty() {
        return None;
    }
    let fs = rec.sample_rate();
    Some(match stat {
        "rms" => rms(x),
        "rms_dyn" => {
            let x0 = x[0];
            (x.iter().map(|v| (v - x0) * (v - x0)).sum::<f64>() / x.len() as f64).sqrt()
        }
        "peak" => x.iter().fold(0.0f64, |m, v| m.max(v.abs())),
        "max" => x.iter().copied().fold(f64::NEG_INFINITY, f64::max),
        "min" => x.iter().copied().fold(f64::INFINITY, f64::min),
        "mean" => x.iter().sum::<f64>() / x.len() as f64,
        "final" => *x.last()?,
        "p2p" => {
            x.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                - x.iter().copied().fold(f64::INFINITY, f64::min)
        }
        "wk_rms" => rms(&iso2631::wk_filter(x, fs)),
        "vdv" => (iso2631::wk_filter(x, fs)
            .iter()
            .map(|v| v.powi(4))
            .sum::<f64>()
            / fs)
            .powf(0.25),
        _ => return None,
    })
}

fn step_metric(name: &str, t: &[f64], z: &[f64], t0: f64, h: f64) -> Option<f64> {
    if h == 0.0 {
        return None;
    }
    // Work with the response normalised to a unit step.
    let y: Vec<f64> = z.iter().map(|v| v / h).collect();
    let after = t.iter().position(|&ti| ti >= t0)?;
    match name {
        "overshoot_pct" => Some(
            100.0 * (y[after..].iter().copied().fold(f64::NEG_INFINITY, f64::max) - 1.0).max(0.0),
        ),
        "rise_time_s" => {
            let t10 = after + y[after..].iter().position(|&v| v >= 0.1)?;
            let t90 = after + y[after..].iter().position(|&v| v >= 0.9)?;
            Some(t[t90] - t[t10])
        }
        "settling_time_s" => {
            let last_out = (after..y.len()).rev().find(|&i| (y[i] - 1.0).abs() > 0.02);
            match last_out {
                None => Some(0.0),
                Some(i) if i + 1 < y.len() => Some(t[i + 1] - t0),
                // Still outside the band at the end: not settled within the run.
                Some(_) => None,
            }
        }
        "steady_state_error_m" => Some((z.last()? - h).abs()),
        _ => None,
    }
}

/// The standard metric names for a record: what the table and JSON show.
pub fn standard_names(rec: &Record, ctx: &Context) -> Vec<String> {
    let mut out = Vec::new();
    let has = |s: &str| rec.names.iter().any(|n| n == s);
    // The body's vertical acceleration: at the CG of the car's chassis, or of a lumped body.
    for sig in ["body_az_mps2", "cg_az_mps2"] {
        if has(sig) {
            for s in ["rms", "peak", "wk_rms", "vdv"] {
                out.push(format!("{s}_{sig}"));
            }
        }
    }
    for s in ["pitch_acc_radps2", "roll_acc_radps2"] {
        if has(s) {
            out.push(format!("rms_{s}"));
        }
    }
    for n in &rec.names {
        if n.ends_with("susp_defl_m") {
            out.push(format!("peak_{n}"));
            out.push(format!("rms_{n}"));
        }
    }
    for n in &rec.names {
        if n.ends_with("tire_force_n") {
            out.push(format!("rms_dyn_{n}"));
            out.push(format!("min_{n}"));
        }
    }
    for n in &rec.names {
        if n == "front_force_n" || n == "rear_force_n" {
            out.push(format!("max_{n}"));
        }
    }
    for n in &rec.names {
        if n.ends_with("actuator_force_n") {
            out.push(format!("peak_{n}"));
        }
    }
    if has("loop_error_m") {
        out.push("max_loop_error_m".into());
    }
    for s in ["camber_deg", "toe_deg"] {
        if has(s) {
            out.push(format!("p2p_{s}"));
        }
    }
    if ctx.step.is_some() && has("body_z_m") {
        for s in [
            "overshoot_pct",
            "rise_time_s",
            "settling_time_s",
            "steady_state_error_m",
        ] {
            out.push(s.into());
        }
    }
    for k in 1..=ctx.modes.len() {
        out.push(format!("mode{k}_freq_hz"));
        out.push(format!("mode{k}_damping_ratio"));
    }
    // The handling metrics of the manoeuvre the record drove.
    if handling::SIGNALS.iter().all(|s| has(s)) {
        for m in handling::METRICS {
            if handling::evaluate(m, rec).is_some() {
                out.push(m.into());
            }
        }
    }
    out
}

/// Evaluate the standard metrics of a record (None where a metric does not apply).
pub fn standard(rec: &Record, ctx: &Context) -> BTreeMap<String, Option<f64>> {
    standard_names(rec, ctx)
        .into_iter()
        .map(|n| {
            let v = evaluate(&n, rec, ctx);
            (n, v)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rec(t: Vec<f64>, z: Vec<f64>) -> Record {
        let mut r = Record::new("c", "m", vec!["body_z_m".into()]);
        for (ti, zi) in t.iter().zip(&z) {
            r.push(*ti, &[*zi]);
        }
        r
    }

    #[test]
    fn step_metrics_of_a_known_second_order_response() {
        // Unit step response of ω² /(s² + 2ζω s + ω²): overshoot exp(−πζ/√(1−ζ²)).
        let (wn, zeta, h) = (2.0 * std::f64::consts::PI, 0.2, 0.05);
        let wd = wn * (1.0f64 - zeta * zeta).sqrt();
        let t: Vec<f64> = (0..20001).map(|i| i as f64 * 1e-3).collect();
        let z: Vec<f64> = t
            .iter()
            .map(|&ti| {
                let tau = (ti - 1.0).max(0.0);
                h * (1.0
                    - (-zeta * wn * tau).exp()
                        * ((wd * tau).cos() + zeta * wn / wd * (wd * tau).sin()))
            })
            .collect();
        let r = rec(t, z);
        let ctx = Context {
            step: Some((1.0, h)),
            modes: vec![],
        };
        let os = evaluate("overshoot_pct", &r, &ctx).unwrap();
        let expect = 100.0 * (-std::f64::consts::PI * zeta / (1.0f64 - zeta * zeta).sqrt()).exp();
        assert!((os - expect).abs() < 0.01, "{os} vs {expect}");
        // 2 % settling of the envelope: exp(−ζωt)/√(1−ζ²) = 0.02, an upper bound.
        let ts = evaluate("settling_time_s", &r, &ctx).unwrap();
        let bound = -(0.02 * (1.0f64 - zeta * zeta).sqrt()).ln() / (zeta * wn);
        assert!(ts <= bound + 1e-3 && ts > 0.7 * bound, "{ts} vs {bound}");
        assert!(evaluate("steady_state_error_m", &r, &ctx).unwrap() < 1e-8);
    }

    #[test]
    fn statistics() {
        let r = rec(vec![0.0, 1.0, 2.0, 3.0], vec![1.0, -3.0, 2.0, 4.0]);
        let c = Context::default();
        assert_eq!(evaluate("peak_body_z_m", &r, &c), Some(4.0));
        assert_eq!(evaluate("p2p_body_z_m", &r, &c), Some(7.0));
        assert_eq!(
            evaluate("rms_body_z_m", &r, &c),
            Some((30.0f64 / 4.0).sqrt())
        );
        assert_eq!(
            evaluate("rms_dyn_body_z_m", &r, &c),
            Some((0.0f64 + 16.0 + 1.0 + 9.0).sqrt() / 2.0)
        );
        assert!(is_known("rms_body_z_m", &r.names));
        assert!(!is_known("rms_nope", &r.names));
        assert!(!is_known("bogus_body_z_m", &r.names));
        assert!(is_known("mode2_freq_hz", &r.names));
    }
}
