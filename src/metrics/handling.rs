//! Handling metrics of a car's record (signals `steer_wheel_deg`, `steer_deg`,
//! `ackermann_steer_deg`, `yaw_rate_radps`, `lat_accel_mps2`, `sideslip_rad`, `roll_rad`,
//! `y_m`), for the standard manoeuvres. Each is `None` where its manoeuvre was not driven.
//!
//! - Steady-state circular driving (ISO 4138, any of its three methods: constant radius,
//!   constant steering-wheel angle, constant speed): least-squares slopes against the lateral
//!   acceleration in g over the quasi-steady samples (the yaw rate changing by less than
//!   0.05 rad/s²) with 0.05 g ≤ |a_y| ≤ 0.4 g —
//!   `understeer_gradient_deg_per_g` of δ_sw/i_s − L·r/V (the steer beyond the Ackermann
//!   angle), `roll_gradient_deg_per_g` (roll, left side up positive), and
//!   `sideslip_gradient_deg_per_g` (the CG's sideslip).
//! - Step steer (ISO 7401): the steering wheel steps (a rise, then held), the yaw rate settles
//!   (its mean over the record's last tenth): `yaw_rate_gain_per_s` (r/δ_sw, (rad/s)/rad),
//!   `lat_accel_gain_mps2_per_deg`, `yaw_rate_response_time_s` and
//!   `lat_accel_response_time_s` (from the steering's 50 % point to 90 % of the steady value),
//!   `yaw_rate_peak_time_s`, `yaw_rate_overshoot_pct`.
//! - Sine with dwell (UN R140, FMVSS 126): from the beginning (BOS) and the completion (COS)
//!   of the steer, `yaw_rate_ratio_1_0s_pct` and `yaw_rate_ratio_1_75s_pct` (the yaw rate
//!   1.0 s and 1.75 s after COS over its first peak after the steering reverses; the
//!   regulations' limits: 35 % and 20 %), `lateral_displacement_m` (of the CG 1.07 s after
//!   BOS, toward the first steer; at least 1.83 m for a car under 3.5 t).

use crate::record::Record;

/// The handling metrics' names.
pub const METRICS: [&str; 12] = [
    "understeer_gradient_deg_per_g",
    "roll_gradient_deg_per_g",
    "sideslip_gradient_deg_per_g",
    "yaw_rate_gain_per_s",
    "lat_accel_gain_mps2_per_deg",
    "yaw_rate_response_time_s",
    "lat_accel_response_time_s",
    "yaw_rate_peak_time_s",
    "yaw_rate_overshoot_pct",
    "yaw_rate_ratio_1_0s_pct",
    "yaw_rate_ratio_1_75s_pct",
    "lateral_displacement_m",
];

/// The signals the handling metrics read.
pub const SIGNALS: [&str; 8] = [
    "steer_wheel_deg",
    "steer_deg",
    "ackermann_steer_deg",
    "yaw_rate_radps",
    "lat_accel_mps2",
    "sideslip_rad",
    "roll_rad",
    "y_m",
];

const G: f64 = 9.80665;

/// The largest yaw acceleration of a quasi-steady sample, rad/s² (a slow ramp's is a tenth
/// of it; a step steer's transient ten times it).
const QUASI_STEADY_RADPS2: f64 = 0.05;

/// A handling metric of `rec`; `None` when the record's manoeuvre is not the metric's.
pub fn evaluate(name: &str, rec: &Record) -> Option<f64> {
    match name {
        "understeer_gradient_deg_per_g" => {
            let s = rec.get("steer_deg")?;
            let a = rec.get("ackermann_steer_deg")?;
            let y: Vec<f64> = s.iter().zip(a).map(|(s, a)| s - a).collect();
            steady_slope(rec, &y)
        }
        "roll_gradient_deg_per_g" => {
            let y: Vec<f64> = rec
                .get("roll_rad")?
                .iter()
                .map(|r| r.to_degrees())
                .collect();
            steady_slope(rec, &y)
        }
        "sideslip_gradient_deg_per_g" => {
            let y: Vec<f64> = rec
                .get("sideslip_rad")?
                .iter()
                .map(|r| r.to_degrees())
                .collect();
            steady_slope(rec, &y)
        }
        "yaw_rate_gain_per_s"
        | "lat_accel_gain_mps2_per_deg"
        | "yaw_rate_response_time_s"
        | "lat_accel_response_time_s"
        | "yaw_rate_peak_time_s"
        | "yaw_rate_overshoot_pct" => step_steer(name, rec),
        "yaw_rate_ratio_1_0s_pct" | "yaw_rate_ratio_1_75s_pct" | "lateral_displacement_m" => {
            sine_dwell(name, rec)
        }
        _ => None,
    }
}

/// The least-squares slope of `y` against a_y/g over the quasi-steady samples: 0.05 g ≤
/// |a_y| ≤ 0.4 g, the yaw rate changing by less than [`QUASI_STEADY_RADPS2`] (its slope over
/// ±0.25 s).
fn steady_slope(rec: &Record, y: &[f64]) -> Option<f64> {
    let ay = rec.get("lat_accel_mps2")?;
    let r = rec.get("yaw_rate_radps")?;
    let t = &rec.time;
    let n = t.len();
    let half = ((0.25 * rec.sample_rate()).round() as usize).max(1);
    let steady = |i: usize| {
        let (a, b) = (i.saturating_sub(half), (i + half).min(n - 1));
        b > a && ((r[b] - r[a]) / (t[b] - t[a])).abs() <= QUASI_STEADY_RADPS2
    };
    let pts: Vec<(f64, f64)> = (0..n)
        .filter(|&i| steady(i))
        .map(|i| (ay[i] / G, y[i]))
        .filter(|(x, _)| (0.05..=0.4).contains(&x.abs()))
        .collect();
    // At least a tenth of a g covered by a hundred samples.
    let (lo, hi) = pts
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
            (l.min(p.0), h.max(p.0))
        });
    if pts.len() < 100 || hi - lo < 0.1 {
        return None;
    }
    let n = pts.len() as f64;
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx) * (p.0 - mx)).sum();
    Some(sxy / sxx)
}

/// The value of `x` at time `t`, linear between samples.
fn at(time: &[f64], x: &[f64], t: f64) -> Option<f64> {
    let i = time.iter().position(|&ti| ti >= t)?;
    if i == 0 {
        return Some(x[0]);
    }
    let f = (t - time[i - 1]) / (time[i] - time[i - 1]);
    Some(x[i - 1] + f * (x[i] - x[i - 1]))
}

fn step_steer(name: &str, rec: &Record) -> Option<f64> {
    let sw = rec.get("steer_wheel_deg")?;
    let t = &rec.time;
    let n = sw.len();
    let last = *sw.last()?;
    // A step: zero at the start, held at its final value over the last half of the record.
    if last == 0.0 || sw[0] != 0.0 || sw[n / 2..].iter().any(|v| (v - last).abs() > 1e-9) {
        return None;
    }
    let t50 = t[sw.iter().position(|v| v.abs() >= 0.5 * last.abs())?];
    let tail = n - n / 10;
    let steady = |x: &[f64]| x[tail..].iter().sum::<f64>() / (n - tail) as f64;
    let r = rec.get("yaw_rate_radps")?;
    let ay = rec.get("lat_accel_mps2")?;
    let (r_ss, ay_ss) = (steady(r), steady(ay));
    let response = |x: &[f64], ss: f64| -> Option<f64> {
        let i = (0..n).find(|&i| t[i] >= t50 && x[i].abs() >= 0.9 * ss.abs())?;
        Some(t[i] - t50)
    };
    let after: Vec<usize> = (0..n).filter(|&i| t[i] >= t50).collect();
    let peak = *after
        .iter()
        .max_by(|&&a, &&b| r[a].abs().total_cmp(&r[b].abs()))?;
    Some(match name {
        "yaw_rate_gain_per_s" => r_ss / last.to_radians(),
        "lat_accel_gain_mps2_per_deg" => ay_ss / last,
        "yaw_rate_response_time_s" => response(r, r_ss)?,
        "lat_accel_response_time_s" => response(ay, ay_ss)?,
        "yaw_rate_peak_time_s" => t[peak] - t50,
        "yaw_rate_overshoot_pct" => 100.0 * (r[peak].abs() - r_ss.abs()) / r_ss.abs(),
        _ => return None,
    })
}

fn sine_dwell(name: &str, rec: &Record) -> Option<f64> {
    let sw = rec.get("steer_wheel_deg")?;
    let t = &rec.time;
    let on: Vec<usize> = (0..sw.len()).filter(|&i| sw[i].abs() > 1e-9).collect();
    let (&first, &lastc) = (on.first()?, on.last()?);
    // Zero before and after, and both signs in between: a sine with dwell.
    if lastc + 1 >= sw.len() || sw[first] == 0.0 {
        return None;
    }
    let s0 = sw[first].signum();
    let rev = (first..=lastc).find(|&i| sw[i].signum() == -s0 && sw[i] != 0.0)?;
    let bos = t[first - first.min(1)];
    let cos = t[lastc + 1];
    let r = rec.get("yaw_rate_radps")?;
    match name {
        "lateral_displacement_m" => {
            let y = rec.get("y_m")?;
            Some(s0 * (at(t, y, bos + 1.07)? - at(t, y, bos)?))
        }
        _ => {
            let span = cos + 1.75;
            if *t.last()? < span {
                return None;
            }
            // The first peak of the yaw rate after the steering reverses (toward the second
            // half-wave: −s0).
            let window: Vec<usize> = (rev..r.len()).filter(|&i| t[i] <= cos).collect();
            let ipk = *window
                .iter()
                .max_by(|&&a, &&b| (-s0 * r[a]).total_cmp(&(-s0 * r[b])))?;
            let peak = r[ipk];
            let after = if name == "yaw_rate_ratio_1_0s_pct" {
                1.0
            } else {
                1.75
            };
            Some(100.0 * at(t, r, cos + after)? / peak)
        }
    }
}
