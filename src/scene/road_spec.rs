//! The `[road]` (and `[longitudinal]`) of a scene: profile kinds and their keys, resolved
//! to road shapes for the left and right tracks.

use super::*;

/// The road as written.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RoadSpec {
    #[serde(rename = "type")]
    kind: String,
    pub(super) speed_kmh: Option<f64>,
    track: Option<String>,
    height_m: Option<f64>,
    amplitude_m: Option<f64>,
    depth_m: Option<f64>,
    at_s: Option<f64>,
    at_m: Option<f64>,
    rise_s: Option<f64>,
    rise_m: Option<f64>,
    length_s: Option<f64>,
    length_m: Option<f64>,
    frequency_hz: Option<f64>,
    wavelength_m: Option<f64>,
    f0_hz: Option<f64>,
    f1_hz: Option<f64>,
    class: Option<String>,
    gd_n0_m3: Option<f64>,
    waviness: Option<f64>,
    seed: Option<u64>,
    correlated: Option<bool>,
    coherence: Option<f64>,
    dx_m: Option<f64>,
    fade_in_m: Option<f64>,
    file: Option<String>,
}

pub(super) fn need(src: &Source, sec: &str, v: Option<f64>, k: &str) -> Result<f64> {
    let val = v.ok_or_else(|| src.error(&[key(sec)], format!("this road type needs {k}")))?;
    if !val.is_finite() {
        return Err(src.error(&[key(sec), key(k)], format!("{val} is not a finite number")));
    }
    Ok(val)
}

pub(super) fn positive(src: &Source, sec: &str, v: Option<f64>, k: &str) -> Result<f64> {
    let val = need(src, sec, v, k)?;
    if val <= 0.0 {
        return Err(src.error(&[key(sec), key(k)], format!("{val} must be above zero")));
    }
    Ok(val)
}

/// A profile, whether it is laid out in distance, and its step (t0 s, h m) if it is one.
pub(super) type ShapeSpec = (Shape, bool, Option<(f64, f64)>);

/// Build the profile of a road (or longitudinal) table; also the step (t0, h) for metrics.
pub(super) fn shape(src: &Source, r: &RoadSpec, sim: &SimSpec, sec: &str) -> Result<ShapeSpec> {
    let distance = r.speed_kmh.is_some();
    let (u, other) = if distance { ("m", "s") } else { ("s", "m") };
    // The coordinate keys must match the mode.
    for (k, present) in [
        ("at", (r.at_s.is_some(), r.at_m.is_some())),
        ("rise", (r.rise_s.is_some(), r.rise_m.is_some())),
        ("length", (r.length_s.is_some(), r.length_m.is_some())),
    ] {
        let wrong = if distance { present.0 } else { present.1 };
        if wrong {
            let why = if distance {
                "a road driven at speed_kmh is laid out in metres"
            } else {
                "a post-rig road (no speed_kmh) is laid out in seconds"
            };
            return Err(src.error(
                &[key(sec), key(&format!("{k}_{other}"))],
                format!("{why}: use {k}_{u}"),
            ));
        }
    }
    let pick = |s: Option<f64>, m: Option<f64>| if distance { m } else { s };
    let at = pick(r.at_s, r.at_m).unwrap_or(0.0);
    let at_key = format!("at_{u}");
    if !at.is_finite() {
        return Err(src.error(&[key(sec), key(&at_key)], "not a finite number"));
    }
    let len_key = format!("length_{u}");
    let mut step = None;
    let s = match r.kind.as_str() {
        "flat" => Shape::Flat,
        "step" => {
            let height = need(src, sec, r.height_m, "height_m")?;
            let rise = pick(r.rise_s, r.rise_m).unwrap_or(0.0);
            if !(rise.is_finite() && rise >= 0.0) {
                return Err(src.error(&[key(sec), key(&format!("rise_{u}"))], format!("{rise} must be zero or more")));
            }
            step = Some((at, height));
            Shape::Step { height, at, rise }
        }
        "half_sine" | "cosine" | "ramp" => {
            let height = need(src, sec, r.height_m, "height_m")?;
            let length = positive(src, sec, pick(r.length_s, r.length_m), &len_key)?;
            match r.kind.as_str() {
                "half_sine" => Shape::HalfSine { height, at, length },
                "cosine" => Shape::Cosine { height, at, length },
                _ => {
                    step = Some((at + length, height));
                    Shape::Ramp { height, at, length }
                }
            }
        }
        "pothole" => {
            // Sharp edges: the road drops by depth_m at `at` and comes back after length.
            let depth = positive(src, sec, r.depth_m, "depth_m")?;
            let length = positive(src, sec, pick(r.length_s, r.length_m), &len_key)?;
            Shape::Pothole { depth, at, length }
        }
        "sine" => {
            let amplitude = need(src, sec, r.amplitude_m, "amplitude_m")?;
            let frequency = if distance {
                1.0 / positive(src, sec, r.wavelength_m, "wavelength_m")?
            } else {
                positive(src, sec, r.frequency_hz, "frequency_hz")?
            };
            Shape::Sine { amplitude, frequency, at }
        }
        "chirp" => {
            if distance {
                return Err(src.error(&[key(sec), key("speed_kmh")], "a chirp is a post-rig input in time: remove speed_kmh"));
            }
            let amplitude = need(src, sec, r.amplitude_m, "amplitude_m")?;
            let f0 = positive(src, sec, r.f0_hz, "f0_hz")?;
            let f1 = positive(src, sec, r.f1_hz, "f1_hz")?;
            let length = positive(src, sec, r.length_s, "length_s")?;
            Shape::Chirp { amplitude, f0, f1, at, length }
        }
        "iso8608" => {
            let speed = r.speed_kmh.ok_or_else(|| src.error(&[key(sec)], "an ISO 8608 road is driven: it needs speed_kmh"))?;
            let gd = match (&r.class, r.gd_n0_m3) {
                (_, Some(g)) => {
                    if !(g.is_finite() && g > 0.0) {
                        return Err(src.error(&[key(sec), key("gd_n0_m3")], format!("{g} must be above zero")));
                    }
                    g
                }
                (Some(c), None) => {
                    let ch = c.chars().next().filter(|_| c.len() == 1);
                    ch.and_then(road::iso8608_gd_n0)
                        .ok_or_else(|| src.error(&[key(sec), key("class")], format!("'{c}' is not an ISO 8608 class (A to H)")))?
                }
                (None, None) => return Err(src.error(&[key(sec)], "an ISO 8608 road needs class (A–H) or gd_n0_m3")),
            };
            let iso = road::Iso8608 {
                gd_n0_m3: gd,
                waviness: r.waviness.unwrap_or(2.0),
                n_min: 0.011,
                n_max: 2.83,
                dx_m: r.dx_m.unwrap_or(0.02),
                fade_in_m: r.fade_in_m.unwrap_or(5.0),
                seed: r.seed.unwrap_or(1),
            };
            if !(iso.dx_m > 0.0 && iso.dx_m <= 0.1) {
                return Err(src.error(&[key(sec), key("dx_m")], format!("{} must be in (0, 0.1] m to resolve the ISO band up to 2.83 cycles/m", iso.dx_m)));
            }
            let length = speed / 3.6 * sim.duration_s + 20.0;
            if !(speed > 0.0 && speed <= MAX_SPEED_KMH) {
                return Err(src.error(&[key(sec), key("speed_kmh")], format!("{speed} km/h must be above zero and at most {MAX_SPEED_KMH} km/h")));
            }
            if length / iso.dx_m > MAX_ROAD_SAMPLES {
                return Err(src.error(&[key(sec), key("dx_m")], format!("{length:.0} m of road at {} m spacing is more than {MAX_ROAD_SAMPLES:e} samples: shorten the run or widen dx_m", iso.dx_m)));
            }
            Shape::Table(iso.generate(length, iso.seed))
        }
        "csv" => {
            let f = r.file.as_ref().ok_or_else(|| src.error(&[key(sec)], "a csv road needs file"))?;
            let base = src.path.parent().unwrap_or(Path::new("."));
            let file = base.join(f);
            if let Err(e) = std::fs::metadata(&file) {
                return Err(src.error(&[key(sec), key("file")], format!("cannot read profile {}: {e}", file.display())));
            }
            let (table, is_distance) = road::read_profile_csv(&file)?;
            if is_distance != distance {
                let why = if distance { "the file is in time_s but the road has speed_kmh" } else { "the file is in distance_m: give speed_kmh" };
                return Err(src.error(&[key(sec), key("file")], why));
            }
            Shape::Table(table)
        }
        other => {
            return Err(src.error(
                &[key(sec), key("type")],
                format!("unknown road '{other}'; expected flat, step, half_sine, cosine, ramp, pothole, sine, chirp, iso8608 or csv"),
            ))
        }
    };
    if let Some((t0, h)) = step.as_mut() {
        if let Some(v) = r.speed_kmh {
            *t0 /= v / 3.6;
        }
        let _ = h;
    }
    Ok((s, distance, step))
}

/// The fastest road speed a scene may drive, km/h.
const MAX_SPEED_KMH: f64 = 500.0;
/// The most samples a generated road profile may have (8 bytes each, twice).
const MAX_ROAD_SAMPLES: f64 = 5e7;

pub(super) fn resolve_road(
    src: &Source,
    scene: &toml::Table,
    sim: &SimSpec,
    model: &ModelSpec,
    sec: &str,
) -> Result<(Road, Option<(f64, f64)>)> {
    let Some(v) = scene.get(sec) else {
        return Ok((Road::with_track(Mode::Time, Shape::Flat, Track::Both), None));
    };
    let r: RoadSpec = typed(src, &[key(sec)], v.clone())?;
    let mode = match r.speed_kmh {
        None => Mode::Time,
        Some(v) if v.is_finite() && v > 0.0 && v <= MAX_SPEED_KMH => {
            Mode::Distance { speed_mps: v / 3.6 }
        }
        Some(v) => {
            return Err(src.error(
                &[key(sec), key("speed_kmh")],
                format!("{v} km/h must be above zero and at most {MAX_SPEED_KMH} km/h"),
            ))
        }
    };
    let track = match r.track.as_deref() {
        None | Some("both") => Track::Both,
        Some("left") => Track::Left,
        Some("right") => Track::Right,
        Some(t) => {
            return Err(src.error(
                &[key(sec), key("track")],
                format!("'{t}': expected both, left or right"),
            ))
        }
    };
    let (shape_l, _, step) = shape(src, &r, sim, sec)?;
    let mut road = Road::with_track(mode, shape_l, track);
    if r.kind == "iso8608" && !r.correlated.unwrap_or(false) && track == Track::Both {
        // The right track: ρ·left + √(1 − ρ²)·(an independent profile from the next seed), the
        // same PSD with a correlation coefficient ρ between the tracks (0: independent).
        let rho = r.coherence.unwrap_or(0.0);
        if !(0.0..=1.0).contains(&rho) {
            return Err(src.error(
                &[key(sec), key("coherence")],
                format!("{rho} must be from 0 to 1"),
            ));
        }
        let mut r2 = r.clone();
        r2.seed = Some(r.seed.unwrap_or(1).wrapping_add(1));
        let indep = shape(src, &r2, sim, sec)?.0;
        road.right = match (&road.left, indep) {
            (Shape::Table(l), Shape::Table(i)) if rho > 0.0 => {
                let w = (1.0 - rho * rho).sqrt();
                let z = l.z.iter().zip(&i.z).map(|(a, b)| rho * a + w * b).collect();
                Shape::Table(road::Table::new(l.xi.clone(), z))
            }
            (_, indep) => indep,
        };
    } else if r.coherence.is_some() {
        return Err(src.error(
            &[key(sec), key("coherence")],
            "applies to an iso8608 road on both tracks that is not `correlated`",
        ));
    }
    let _ = model;
    let step = if track == Track::Both { step } else { None };
    Ok((road, step))
}
