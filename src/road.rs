//! Road inputs: profiles in time (a post rig) or in distance (driving at speed), bound to the
//! wheels of a plant. Heights in m, positive up; velocities in m/s.
//!
//! A profile is a function z(ξ) of one coordinate ξ: time in s for a post rig, or distance
//! along the road in m when driving. When driving at speed v the wheel at longitudinal offset
//! `x_m` (0 at the front axle, negative behind it) sees ξ = v·t + x_m, so the rear axle
//! follows the front with the wheelbase delay.
//!
//! A step with zero rise time is an exact jump. Its road velocity is a Dirac impulse, which is
//! not sampled: it is reported as a [`Jump`], and the plant applies the impulse it causes
//! (for a tyre damper c_t: an impulse c_t·Δh on the wheel).

use std::f64::consts::PI;
use std::path::Path;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rustfft::{num_complex::Complex, FftPlanner};

use crate::error::{Error, Location, Result};

/// Which side of the vehicle a wheel is on (ISO 8855: +Y is left).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Side {
    Left,
    Right,
    /// A single track model (quarter car, bicycle half car).
    Centre,
}

/// Where a wheel sits, for the road to know what it sees.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelSite {
    /// Longitudinal offset from the front axle, m (ISO X forward; rear wheels negative).
    pub x_m: f64,
    pub side: Side,
}

/// Which wheels a bump is under.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Track {
    Both,
    Left,
    Right,
}

/// One road profile z(ξ).
#[derive(Debug, Clone)]
pub enum Shape {
    Flat,
    /// Step of `height` at `at`; `rise` 0 is an exact jump, otherwise a half-cosine ramp.
    Step {
        height: f64,
        at: f64,
        rise: f64,
    },
    /// Half-sine bump of `height` over [at, at + length].
    HalfSine {
        height: f64,
        at: f64,
        length: f64,
    },
    /// One full (1 − cos) wave of `height` over [at, at + length].
    Cosine {
        height: f64,
        at: f64,
        length: f64,
    },
    /// Linear ramp from 0 at `at` to `height` at `at + length`, then level.
    Ramp {
        height: f64,
        at: f64,
        length: f64,
    },
    /// Sine of `amplitude` and `frequency` (per unit of ξ) starting at `at`.
    Sine {
        amplitude: f64,
        frequency: f64,
        at: f64,
    },
    /// Linear chirp from `f0` to `f1` over [at, at + length].
    Chirp {
        amplitude: f64,
        f0: f64,
        f1: f64,
        at: f64,
        length: f64,
    },
    /// Sampled profile, linearly interpolated; held at its end values. Two points with the
    /// same ξ make a jump.
    Table(Table),
    /// A sharp-edged pothole: the road drops by `depth` at `at` and comes back up at
    /// `at + length`.
    Pothole {
        depth: f64,
        at: f64,
        length: f64,
    },
    /// Sine with dwell (UN R140, FMVSS 126): from `at`, a sine of `amplitude` and
    /// `frequency` through three quarters of its period (up to +A, down to −A), held at −A for
    /// `dwell`, then its last quarter back to zero, and zero after.
    SineDwell {
        amplitude: f64,
        frequency: f64,
        at: f64,
        dwell: f64,
    },
}

/// A sampled profile (ξ ascending, non-decreasing).
#[derive(Debug, Clone)]
pub struct Table {
    pub xi: Vec<f64>,
    pub z: Vec<f64>,
    /// Uniform grid spacing, when the samples are uniform (fast lookup).
    uniform: Option<f64>,
}

impl Table {
    /// A table from samples; `xi` must be non-decreasing with at least two points.
    pub fn new(xi: Vec<f64>, z: Vec<f64>) -> Self {
        let n = xi.len();
        let uniform = if n >= 2 {
            let h = (xi[n - 1] - xi[0]) / (n - 1) as f64;
            let ok = h > 0.0
                && xi
                    .iter()
                    .enumerate()
                    .all(|(i, &x)| (x - (xi[0] + i as f64 * h)).abs() <= 1e-9 * h.max(1.0));
            ok.then_some(h)
        } else {
            None
        };
        Table { xi, z, uniform }
    }

    /// Segment index i with xi[i] ≤ x < xi[i+1] (right-continuous), or the left limit.
    fn segment(&self, x: f64, left: bool) -> Option<usize> {
        let n = self.xi.len();
        if x < self.xi[0] || x > self.xi[n - 1] || (left && x <= self.xi[0]) {
            return None;
        }
        if let Some(h) = self.uniform {
            let f = (x - self.xi[0]) / h;
            let mut i = f.floor() as usize;
            if left && (f - f.round()).abs() < 1e-12 && f.round() as usize > 0 {
                i = f.round() as usize - 1;
            }
            return Some(i.min(n - 2));
        }
        // Binary search: the last i with xi[i] <= x (or < x for the left limit).
        let i = if left {
            self.xi.partition_point(|&v| v < x)
        } else {
            self.xi.partition_point(|&v| v <= x)
        };
        Some(i.saturating_sub(1).min(n - 2))
    }

    fn eval(&self, x: f64, left: bool) -> (f64, f64) {
        let n = self.xi.len();
        match self.segment(x, left) {
            None => {
                if x <= self.xi[0] {
                    (self.z[0], 0.0)
                } else {
                    (self.z[n - 1], 0.0)
                }
            }
            Some(i) => {
                let (x0, x1) = (self.xi[i], self.xi[i + 1]);
                if x1 <= x0 {
                    return (self.z[i + 1], 0.0);
                }
                let s = (self.z[i + 1] - self.z[i]) / (x1 - x0);
                (self.z[i] + s * (x - x0), s)
            }
        }
    }

    /// Jumps: (ξ, Δz) where two samples share a ξ.
    fn jumps(&self) -> Vec<(f64, f64)> {
        self.xi
            .windows(2)
            .zip(self.z.windows(2))
            .filter(|(x, _)| x[1] == x[0])
            .map(|(x, z)| (x[0], z[1] - z[0]))
            .filter(|(_, dz)| *dz != 0.0)
            .collect()
    }
}

impl Shape {
    /// Height and slope dz/dξ at ξ. `left` asks for the left limit (just before ξ), which
    /// differs from the value only at a jump.
    #[inline]
    pub fn eval(&self, x: f64, left: bool) -> (f64, f64) {
        match *self {
            Shape::Flat => (0.0, 0.0),
            Shape::Step { height, at, rise } => {
                if rise <= 0.0 {
                    if x > at || (x == at && !left) {
                        (height, 0.0)
                    } else {
                        (0.0, 0.0)
                    }
                } else if x <= at {
                    (0.0, 0.0)
                } else if x >= at + rise {
                    (height, 0.0)
                } else {
                    let p = PI * (x - at) / rise;
                    (
                        0.5 * height * (1.0 - p.cos()),
                        0.5 * height * p.sin() * PI / rise,
                    )
                }
            }
            Shape::HalfSine { height, at, length } => {
                if x <= at || x >= at + length {
                    (0.0, 0.0)
                } else {
                    let p = PI * (x - at) / length;
                    (height * p.sin(), height * p.cos() * PI / length)
                }
            }
            Shape::Cosine { height, at, length } => {
                if x <= at || x >= at + length {
                    (0.0, 0.0)
                } else {
                    let p = 2.0 * PI * (x - at) / length;
                    (
                        0.5 * height * (1.0 - p.cos()),
                        0.5 * height * p.sin() * 2.0 * PI / length,
                    )
                }
            }
            Shape::Ramp { height, at, length } => {
                if x <= at {
                    (0.0, 0.0)
                } else if x >= at + length {
                    (height, 0.0)
                } else {
                    (height * (x - at) / length, height / length)
                }
            }
            Shape::Sine {
                amplitude,
                frequency,
                at,
            } => {
                if x <= at {
                    (0.0, 0.0)
                } else {
                    let w = 2.0 * PI * frequency;
                    let p = w * (x - at);
                    (amplitude * p.sin(), amplitude * w * p.cos())
                }
            }
            Shape::Chirp {
                amplitude,
                f0,
                f1,
                at,
                length,
            } => {
                if x <= at || x >= at + length {
                    (0.0, 0.0)
                } else {
                    let tau = x - at;
                    let rate = (f1 - f0) / length;
                    let phase = 2.0 * PI * (f0 * tau + 0.5 * rate * tau * tau);
                    let dphase = 2.0 * PI * (f0 + rate * tau);
                    (amplitude * phase.sin(), amplitude * dphase * phase.cos())
                }
            }
            Shape::Table(ref t) => t.eval(x, left),
            Shape::Pothole { depth, at, length } => {
                let after = |edge: f64| x > edge || (x == edge && !left);
                if after(at) && !after(at + length) {
                    (-depth, 0.0)
                } else {
                    (0.0, 0.0)
                }
            }
            Shape::SineDwell {
                amplitude,
                frequency,
                at,
                dwell,
            } => {
                let w = 2.0 * PI * frequency;
                let three_quarters = 0.75 / frequency;
                let tau = x - at;
                let sine = |t: f64| (amplitude * (w * t).sin(), amplitude * w * (w * t).cos());
                if tau <= 0.0 || tau >= 1.0 / frequency + dwell {
                    (0.0, 0.0)
                } else if tau <= three_quarters {
                    sine(tau)
                } else if tau <= three_quarters + dwell {
                    (-amplitude, 0.0)
                } else {
                    sine(tau - dwell)
                }
            }
        }
    }

    /// When a shape that starts and ends at zero is over (`None` for one that goes on).
    pub fn end(&self) -> Option<f64> {
        match *self {
            Shape::SineDwell {
                frequency,
                at,
                dwell,
                ..
            } => Some(at + 1.0 / frequency + dwell),
            Shape::HalfSine { at, length, .. } | Shape::Cosine { at, length, .. } => {
                Some(at + length)
            }
            _ => None,
        }
    }

    /// The same profile with every height times `k` (its shape and timing kept).
    pub fn scaled(&self, k: f64) -> Shape {
        let mut s = self.clone();
        match &mut s {
            Shape::Flat => {}
            Shape::Step { height, .. }
            | Shape::HalfSine { height, .. }
            | Shape::Cosine { height, .. }
            | Shape::Ramp { height, .. } => *height *= k,
            Shape::Sine { amplitude, .. }
            | Shape::Chirp { amplitude, .. }
            | Shape::SineDwell { amplitude, .. } => *amplitude *= k,
            Shape::Table(t) => {
                let z: Vec<f64> = t.z.iter().map(|z| z * k).collect();
                *t = Table::new(t.xi.clone(), z);
            }
            Shape::Pothole { depth, .. } => *depth *= k,
        }
        s
    }

    /// Exact jumps of this profile, as (ξ, Δz).
    pub fn jumps(&self) -> Vec<(f64, f64)> {
        match *self {
            Shape::Step { height, at, rise } if rise <= 0.0 && height != 0.0 => vec![(at, height)],
            Shape::Table(ref t) => t.jumps(),
            Shape::Pothole { depth, at, length } => vec![(at, -depth), (at + length, depth)],
            _ => vec![],
        }
    }
}

/// ISO 8608 road class A–H: the geometric mean of Gd(n0) at n0 = 0.1 cycles/m, in m³.
/// Class A is 16e-6 m³ and each class is four times the one before.
pub fn iso8608_gd_n0(class: char) -> Option<f64> {
    let idx = "ABCDEFGH".find(class.to_ascii_uppercase())?;
    Some(16e-6 * 4f64.powi(idx as i32))
}

/// Parameters of an ISO 8608 random profile.
#[derive(Debug, Clone)]
pub struct Iso8608 {
    /// Displacement PSD at n0 = 0.1 cycles/m, m³.
    pub gd_n0_m3: f64,
    /// Waviness exponent w (2 in the standard).
    pub waviness: f64,
    /// Spatial frequency band generated, cycles/m.
    pub n_min: f64,
    pub n_max: f64,
    /// Grid spacing of the generated profile, m.
    pub dx_m: f64,
    /// Length over which the profile fades in from zero, m.
    pub fade_in_m: f64,
    pub seed: u64,
}

/// Spatial reference frequency of ISO 8608, cycles/m.
pub const ISO8608_N0: f64 = 0.1;

impl Iso8608 {
    /// One-sided displacement PSD Gd(n), m³.
    pub fn gd(&self, n: f64) -> f64 {
        self.gd_n0_m3 * (n / ISO8608_N0).powf(-self.waviness)
    }

    /// Generate a profile covering [0, length_m] by the inverse FFT of harmonics with
    /// amplitudes sqrt(2·Gd(n)·Δn) and uniformly random phases (seeded, reproducible).
    pub fn generate(&self, length_m: f64, seed: u64) -> Table {
        let n_req = (length_m / self.dx_m).ceil().max(16.0) as usize;
        let n = n_req.next_power_of_two() * 2;
        let len = n as f64 * self.dx_m;
        let dn = 1.0 / len;
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut spec = vec![Complex::new(0.0, 0.0); n];
        for (k, bin) in spec.iter_mut().enumerate().take(n / 2).skip(1) {
            // Draw for every bin so the phases do not depend on the band limits.
            let phi: f64 = rng.random::<f64>() * 2.0 * PI;
            let nk = k as f64 * dn;
            if nk < self.n_min || nk > self.n_max {
                continue;
            }
            let a = (2.0 * self.gd(nk) * dn).sqrt();
            *bin = Complex::from_polar(0.5 * a, phi);
        }
        for k in 1..n / 2 {
            spec[n - k] = spec[k].conj();
        }
        FftPlanner::new().plan_fft_inverse(n).process(&mut spec);
        let xi: Vec<f64> = (0..n).map(|j| j as f64 * self.dx_m).collect();
        let z: Vec<f64> = spec
            .iter()
            .zip(&xi)
            .map(|(c, &x)| {
                let w = if self.fade_in_m > 0.0 && x < self.fade_in_m {
                    0.5 * (1.0 - (PI * x / self.fade_in_m).cos())
                } else {
                    1.0
                };
                c.re * w
            })
            .collect();
        Table::new(xi, z)
    }
}

/// How the profile coordinate ξ advances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Mode {
    /// ξ is time: every wheel sees the profile at the same time (a post rig).
    Time,
    /// ξ is distance: the vehicle drives at `speed_mps`.
    Distance { speed_mps: f64 },
}

/// A road: profiles for the left and right tracks, and how they are traversed.
#[derive(Debug, Clone)]
pub struct Road {
    pub mode: Mode,
    pub left: Shape,
    pub right: Shape,
}

/// A jump of the road height under one wheel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jump {
    pub time_s: f64,
    pub wheel: usize,
    pub dz_m: f64,
}

/// A road bound to the wheels of a plant.
#[derive(Debug, Clone)]
pub struct WheelRoad {
    road: Road,
    sites: Vec<WheelSite>,
    jumps: Vec<Jump>,
    /// The road fed from outside instead of `road` (an FMU's inputs), when it is.
    fed: Option<Fed>,
}

/// A road fed from outside, one wheel at a time: from `t0_s` on, under wheel `w`, the height
/// `z_m[w] + vz_mps[w]·(t − t0_s)` and the rate `vz_mps[w]` (a first-order hold of what a
/// co-simulation master gives at a communication point).
#[derive(Debug, Clone)]
struct Fed {
    t0_s: f64,
    z_m: Vec<f64>,
    vz_mps: Vec<f64>,
}

impl Road {
    /// The same road with every height times `k`.
    pub fn scaled(&self, k: f64) -> Road {
        Road {
            mode: self.mode,
            left: self.left.scaled(k),
            right: self.right.scaled(k),
        }
    }

    /// A road with one profile under the chosen track(s).
    pub fn with_track(mode: Mode, shape: Shape, track: Track) -> Road {
        let (left, right) = match track {
            Track::Both => (shape.clone(), shape),
            Track::Left => (shape, Shape::Flat),
            Track::Right => (Shape::Flat, shape),
        };
        Road { mode, left, right }
    }

    /// Bind to wheels. Centre-track wheels see the left profile.
    pub fn bind(&self, sites: &[WheelSite]) -> WheelRoad {
        let mut jumps = Vec::new();
        for (w, site) in sites.iter().enumerate() {
            let shape = match site.side {
                Side::Right => &self.right,
                _ => &self.left,
            };
            for (xi, dz) in shape.jumps() {
                let t = match self.mode {
                    Mode::Time => xi,
                    Mode::Distance { speed_mps } => (xi - site.x_m) / speed_mps,
                };
                if t > 0.0 {
                    jumps.push(Jump {
                        time_s: t,
                        wheel: w,
                        dz_m: dz,
                    });
                }
            }
        }
        jumps.sort_by(|a, b| a.time_s.total_cmp(&b.time_s));
        WheelRoad {
            road: self.clone(),
            sites: sites.to_vec(),
            jumps,
            fed: None,
        }
    }
}

impl WheelRoad {
    /// A road fed from outside under `sites` (flat, 0 m, until [`WheelRoad::feed`]): a
    /// co-simulation master's road inputs. It has no jumps of its own; the caller applies a
    /// change of height between two feeds as a jump (the plant's `jump`).
    pub fn fed(sites: &[WheelSite]) -> WheelRoad {
        WheelRoad {
            road: Road::with_track(Mode::Time, Shape::Flat, Track::Both),
            sites: sites.to_vec(),
            jumps: Vec::new(),
            fed: Some(Fed {
                t0_s: 0.0,
                z_m: vec![0.0; sites.len()],
                vz_mps: vec![0.0; sites.len()],
            }),
        }
    }

    /// From `t0_s` on, the height `z_m[w] + vz_mps[w]·(t − t0_s)` (m, positive up) and the
    /// rate `vz_mps[w]` (m/s) under wheel `w`, of a road made by [`WheelRoad::fed`] (a road
    /// from a scene ignores it). Missing wheels keep what they had.
    pub fn feed(&mut self, t0_s: f64, z_m: &[f64], vz_mps: &[f64]) {
        if let Some(f) = self.fed.as_mut() {
            f.t0_s = t0_s;
            for (a, b) in f.z_m.iter_mut().zip(z_m) {
                *a = *b;
            }
            for (a, b) in f.vz_mps.iter_mut().zip(vz_mps) {
                *a = *b;
            }
        }
    }

    pub fn wheel_count(&self) -> usize {
        self.sites.len()
    }

    /// Road height and vertical velocity under every wheel at time `t`; `left` gives the
    /// values just before `t` (they differ only at a jump).
    #[inline]
    pub fn sample(&self, t: f64, left: bool, z: &mut [f64], vz: &mut [f64]) {
        if let Some(f) = &self.fed {
            for w in 0..self.sites.len() {
                z[w] = f.z_m[w] + f.vz_mps[w] * (t - f.t0_s);
                vz[w] = f.vz_mps[w];
            }
            return;
        }
        for (w, site) in self.sites.iter().enumerate() {
            let shape = match site.side {
                Side::Right => &self.road.right,
                _ => &self.road.left,
            };
            let (h, s) = match self.road.mode {
                Mode::Time => shape.eval(t, left),
                Mode::Distance { speed_mps } => {
                    let (h, s) = shape.eval(speed_mps * t + site.x_m, left);
                    (h, s * speed_mps)
                }
            };
            z[w] = h;
            vz[w] = s;
        }
    }

    /// Driving speed, m/s, when the road is laid out in distance.
    pub fn speed_mps(&self) -> Option<f64> {
        if self.fed.is_some() {
            return None;
        }
        match self.road.mode {
            Mode::Distance { speed_mps } => Some(speed_mps),
            Mode::Time => None,
        }
    }

    /// The last time (s) at which every wheel's profile is still defined: a sampled profile
    /// ends, an analytic one does not (`None`). A run beyond it would see a made-up road.
    pub fn defined_until_s(&self) -> Option<f64> {
        if self.fed.is_some() {
            return None;
        }
        self.sites
            .iter()
            .filter_map(|site| {
                let shape = match site.side {
                    Side::Right => &self.road.right,
                    _ => &self.road.left,
                };
                let Shape::Table(t) = shape else {
                    return None;
                };
                let end = *t.xi.last()?;
                Some(match self.road.mode {
                    Mode::Time => end,
                    Mode::Distance { speed_mps } => (end - site.x_m) / speed_mps,
                })
            })
            .reduce(f64::min)
    }

    /// Exact jumps after t = 0, in time order.
    pub fn jumps(&self) -> &[Jump] {
        &self.jumps
    }
}

/// Read a profile from CSV with a header `time_s,road_z_m` or `distance_m,road_z_m`.
/// Returns the table and whether ξ is distance.
pub fn read_profile_csv(path: &Path) -> Result<(Table, bool)> {
    let loc = || Location::file(path);
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| Error::input(loc(), format!("cannot read profile: {e}")))?;
    crate::inputs::note(path);
    let headers = rdr
        .headers()
        .map_err(|e| Error::input(loc(), format!("cannot read header: {e}")))?
        .clone();
    let find = |name: &str| headers.iter().position(|h| h == name);
    let (xcol, is_distance) = match (find("time_s"), find("distance_m")) {
        (Some(i), None) => (i, false),
        (None, Some(i)) => (i, true),
        _ => {
            return Err(Error::input(
                loc().with_line(Some(1)),
                "header must have exactly one of the columns time_s or distance_m",
            ))
        }
    };
    let zcol = find("road_z_m")
        .ok_or_else(|| Error::input(loc().with_line(Some(1)), "header has no column road_z_m"))?;
    let (mut xi, mut z) = (Vec::new(), Vec::new());
    for (i, rec) in rdr.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| Error::input(loc().with_line(Some(line)), e.to_string()))?;
        let get = |c: usize, name: &str| -> Result<f64> {
            let v: f64 = rec.get(c).and_then(|s| s.parse().ok()).ok_or_else(|| {
                Error::input(
                    loc().with_line(Some(line)).with_element(name),
                    "not a number",
                )
            })?;
            if !v.is_finite() {
                return Err(Error::input(
                    loc().with_line(Some(line)).with_element(name),
                    "not finite",
                ));
            }
            Ok(v)
        };
        let x = get(xcol, headers.get(xcol).unwrap_or_default())?;
        let h = get(zcol, "road_z_m")?;
        if let Some(&prev) = xi.last() {
            if x < prev {
                return Err(Error::input(
                    loc()
                        .with_line(Some(line))
                        .with_element(headers.get(xcol).unwrap_or_default()),
                    format!(
                        "{x} is less than the row before ({prev}): the column must not decrease"
                    ),
                ));
            }
        }
        xi.push(x);
        z.push(h);
    }
    if xi.len() < 2 {
        return Err(Error::input(loc(), "a profile needs at least two rows"));
    }
    Ok((Table::new(xi, z), is_distance))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_jump_has_left_limit() {
        let s = Shape::Step {
            height: 0.1,
            at: 1.0,
            rise: 0.0,
        };
        assert_eq!(s.eval(1.0, true).0, 0.0);
        assert_eq!(s.eval(1.0, false).0, 0.1);
        assert_eq!(s.jumps(), vec![(1.0, 0.1)]);
    }

    #[test]
    fn bumps_have_consistent_slopes() {
        let shapes = [
            Shape::HalfSine {
                height: 0.05,
                at: 1.0,
                length: 0.7,
            },
            Shape::Cosine {
                height: 0.05,
                at: 1.0,
                length: 0.7,
            },
            Shape::Step {
                height: 0.05,
                at: 1.0,
                rise: 0.3,
            },
            Shape::Chirp {
                amplitude: 0.01,
                f0: 0.5,
                f1: 5.0,
                at: 0.2,
                length: 3.0,
            },
            Shape::Sine {
                amplitude: 0.01,
                frequency: 1.3,
                at: 0.2,
            },
        ];
        for s in &shapes {
            for i in 1..300 {
                let x = i as f64 * 0.01 + 0.0005;
                let h = 1e-6;
                let fd = (s.eval(x + h, false).0 - s.eval(x - h, false).0) / (2.0 * h);
                assert!((fd - s.eval(x, false).1).abs() < 1e-4, "{s:?} at {x}");
            }
        }
    }

    #[test]
    fn distance_mode_delays_rear_wheel() {
        let road = Road::with_track(
            Mode::Distance { speed_mps: 10.0 },
            Shape::Step {
                height: 0.02,
                at: 5.0,
                rise: 0.0,
            },
            Track::Left,
        );
        let sites = [
            WheelSite {
                x_m: 0.0,
                side: Side::Left,
            },
            WheelSite {
                x_m: 0.0,
                side: Side::Right,
            },
            WheelSite {
                x_m: -2.5,
                side: Side::Left,
            },
        ];
        let wr = road.bind(&sites);
        let j = wr.jumps();
        assert_eq!(j.len(), 2);
        assert!((j[0].time_s - 0.5).abs() < 1e-12 && j[0].wheel == 0);
        assert!((j[1].time_s - 0.75).abs() < 1e-12 && j[1].wheel == 2);
    }

    #[test]
    fn table_interpolates_and_jumps() {
        let t = Table::new(vec![0.0, 1.0, 1.0, 2.0], vec![0.0, 1.0, 3.0, 3.0]);
        assert_eq!(t.eval(0.5, false), (0.5, 1.0));
        assert_eq!(t.eval(1.0, true).0, 1.0);
        assert_eq!(t.eval(1.0, false).0, 3.0);
        assert_eq!(t.jumps(), vec![(1.0, 2.0)]);
        let u = Table::new(vec![0.0, 0.5, 1.0], vec![0.0, 1.0, 0.0]);
        assert_eq!(u.eval(0.75, false), (0.5, -2.0));
        assert_eq!(u.eval(0.5, true), (1.0, 2.0));
    }
}
