//! A car's driver inputs in a scene: `[steering]`, the steering-wheel angle against time (the
//! standard manoeuvres' inputs), and `[speed]`, the speed the driver holds.

use super::*;

/// `[steering]` of a car: the steering-wheel angle, deg, left (counter-clockwise) positive.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SteeringSpec {
    #[serde(rename = "type")]
    kind: String,
    /// Step and ramp: the angle reached; sine and sine with dwell: the amplitude.
    angle_deg: Option<f64>,
    at_s: Option<f64>,
    /// A step's rise (half-cosine), s (default 0: a jump rounded to the time step).
    rise_s: Option<f64>,
    /// A ramp's length, s.
    length_s: Option<f64>,
    frequency_hz: Option<f64>,
    /// Sine with dwell: the hold at the second peak, s (UN R140 / FMVSS 126: 0.5).
    dwell_s: Option<f64>,
    /// A table: times (s, ascending) and angles (deg), linear between, held at the ends.
    times_s: Option<Vec<f64>>,
    angles_deg: Option<Vec<f64>>,
    /// A path driver's circle (ISO 4138 constant radius): its radius, m, and `direction`
    /// ("left" or "right").
    radius_m: Option<f64>,
    direction: Option<String>,
    /// ISO 3888-1's lane change: its lateral offset (m, default 3.5, to the left) and where
    /// its first section starts (m ahead of the CG's start, default 20).
    offset_m: Option<f64>,
    start_m: Option<f64>,
    /// A path driver's preview time, s (default 1.0 on a circle, 0.15 in the lane change).
    preview_s: Option<f64>,
}

/// The steering: the wheel's angle against time (rad), or a driver following a path of
/// `length` m (the run's reach).
pub(super) fn steering(
    src: &Source,
    v: &toml::Value,
    length: f64,
) -> Result<crate::plant::car::Steering> {
    use crate::plant::car::{Path, PathDriver, Steering};
    let sec = "steering";
    let s: SteeringSpec = typed(src, &[key(sec)], v.clone())?;
    let preview = |d: f64| -> Result<f64> {
        let p = s.preview_s.unwrap_or(d);
        if !(p.is_finite() && (0.05..=5.0).contains(&p)) {
            return Err(src.error(&[key(sec), key("preview_s")], "must lie in [0.05, 5] s"));
        }
        Ok(p)
    };
    match s.kind.as_str() {
        "circle" => {
            let r = road_spec::positive(src, sec, s.radius_m, "radius_m")?;
            if !(5.0..=10_000.0).contains(&r) {
                return Err(src.error(&[key(sec), key("radius_m")], "must lie in [5, 10000] m"));
            }
            let left = match s.direction.as_deref() {
                None | Some("left") => true,
                Some("right") => false,
                Some(d) => {
                    return Err(src.error(
                        &[key(sec), key("direction")],
                        format!("'{d}': \"left\" or \"right\""),
                    ))
                }
            };
            Ok(Steering::Path(PathDriver::new(
                Path::circle(r, left, length),
                preview(1.0)?,
            )))
        }
        "iso3888_1" => {
            let off = s.offset_m.unwrap_or(3.5);
            let start = s.start_m.unwrap_or(20.0);
            if !(off.is_finite() && off.abs() <= 10.0) {
                return Err(src.error(&[key(sec), key("offset_m")], "must lie in [-10, 10] m"));
            }
            if !(start.is_finite() && start >= 0.0) {
                return Err(src.error(&[key(sec), key("start_m")], "must be zero or more, m"));
            }
            // No integral on a lane change: the path turns away before an offset could settle.
            let mut d = PathDriver::new(
                Path::lane_change(start, off, length.max(start + 150.0)),
                preview(0.15)?,
            );
            d.integral_gain = 0.0;
            Ok(Steering::Path(d))
        }
        _ => Ok(Steering::Wheel(wheel_angle(src, &s)?)),
    }
}

/// The steering-wheel angle against time, rad.
fn wheel_angle(src: &Source, s: &SteeringSpec) -> Result<Shape> {
    let sec = "steering";
    let at = |k: &str| vec![key(sec), key(k)];
    let deg = |x: Option<f64>, k: &str| -> Result<f64> {
        let x = road_spec::need(src, sec, x, k)?;
        if x.abs() > 1080.0 {
            return Err(src.error(
                &at(k),
                format!("{x}° is more than three turns of the wheel"),
            ));
        }
        Ok(x.to_radians())
    };
    let start = s.at_s.unwrap_or(0.0);
    if !(start.is_finite() && start >= 0.0) {
        return Err(src.error(&at("at_s"), "must be zero or more, s"));
    }
    Ok(match s.kind.as_str() {
        "step" => {
            let rise = s.rise_s.unwrap_or(0.0);
            if !(rise.is_finite() && rise >= 0.0) {
                return Err(src.error(&at("rise_s"), "must be zero or more, s"));
            }
            Shape::Step {
                height: deg(s.angle_deg, "angle_deg")?,
                at: start,
                // An exact jump of the steering wheel would ask the rack to jump: the shortest
                // rise is one time step's worth, set by the plant's servo.
                rise: rise.max(1e-3),
            }
        }
        "ramp" => Shape::Ramp {
            height: deg(s.angle_deg, "angle_deg")?,
            at: start,
            length: road_spec::positive(src, sec, s.length_s, "length_s")?,
        },
        "sine" => Shape::Sine {
            amplitude: deg(s.angle_deg, "angle_deg")?,
            frequency: road_spec::positive(src, sec, s.frequency_hz, "frequency_hz")?,
            at: start,
        },
        "sine_dwell" => Shape::SineDwell {
            amplitude: deg(s.angle_deg, "angle_deg")?,
            frequency: road_spec::positive(src, sec, s.frequency_hz, "frequency_hz")?,
            at: start,
            dwell: {
                let d = s.dwell_s.unwrap_or(0.5);
                if !(d.is_finite() && d >= 0.0) {
                    return Err(src.error(&at("dwell_s"), "must be zero or more, s"));
                }
                d
            },
        },
        "table" => {
            let (Some(t), Some(a)) = (&s.times_s, &s.angles_deg) else {
                return Err(src.error(&[key(sec)], "a table needs times_s and angles_deg"));
            };
            if t.len() != a.len() || t.len() < 2 {
                return Err(src.error(
                    &at("angles_deg"),
                    format!(
                        "{} angles for {} times: as many as the times, two or more",
                        a.len(),
                        t.len()
                    ),
                ));
            }
            if t.windows(2).any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater)) || t.iter().any(|x| !x.is_finite()) {
                return Err(src.error(&at("times_s"), "must be finite and ascending"));
            }
            let mut rad = Vec::with_capacity(a.len());
            for x in a {
                rad.push(deg(Some(*x), "angles_deg")?);
            }
            Shape::Table(road::Table::new(t.clone(), rad))
        }
        other => {
            return Err(src.error(
                &at("type"),
                format!("unknown steering '{other}'; expected step, ramp, sine, sine_dwell, table, circle or iso3888_1"),
            ))
        }
    })
}

/// `[speed]`: `speed_kmh` held, `type = "coast"` from `speed_kmh` (no drive or brake), or
/// `type = "ramp"` from `from_kmh` to `to_kmh` over `length_s` from `at_s`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct SpeedSpec {
    #[serde(rename = "type")]
    kind: Option<String>,
    speed_kmh: Option<f64>,
    from_kmh: Option<f64>,
    to_kmh: Option<f64>,
    at_s: Option<f64>,
    length_s: Option<f64>,
}

/// The speed the driver holds against time (m/s), and whether the car coasts instead.
pub(super) fn speed(src: &Source, v: &toml::Value) -> Result<(Shape, bool)> {
    let sec = "speed";
    let at = |k: &str| vec![key(sec), key(k)];
    let s: SpeedSpec = typed(src, &[key(sec)], v.clone())?;
    let kmh = |x: Option<f64>, k: &str| -> Result<f64> {
        let x = road_spec::need(src, sec, x, k)?;
        if !(0.0..=300.0).contains(&x) {
            return Err(src.error(&at(k), format!("{x} km/h must lie in [0, 300] km/h")));
        }
        Ok(x / 3.6)
    };
    match s.kind.as_deref() {
        None | Some("hold") | Some("coast") => {
            let v = kmh(s.speed_kmh, "speed_kmh")?;
            // A ramp of zero rise from v at t = 0: a constant.
            Ok((
                Shape::Table(road::Table::new(vec![0.0, 1.0], vec![v, v])),
                s.kind.as_deref() == Some("coast"),
            ))
        }
        Some("ramp") => {
            let (v0, v1) = (kmh(s.from_kmh, "from_kmh")?, kmh(s.to_kmh, "to_kmh")?);
            let t0 = s.at_s.unwrap_or(0.0);
            if !(t0.is_finite() && t0 >= 0.0) {
                return Err(src.error(&at("at_s"), "must be zero or more, s"));
            }
            let len = road_spec::positive(src, sec, s.length_s, "length_s")?;
            Ok((
                Shape::Table(road::Table::new(
                    vec![0.0, t0.max(1e-9), t0 + len],
                    vec![v0, v0, v1],
                )),
                false,
            ))
        }
        Some(other) => Err(src.error(
            &at("type"),
            format!("unknown speed '{other}'; expected hold (speed_kmh), coast or ramp"),
        )),
    }
}
