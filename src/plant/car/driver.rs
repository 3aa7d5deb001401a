//! A path-following driver: the front axle held on the path by Stanley's controller (the
//! heading error plus atan(k·e/V) of the front axle's lateral error e) with the path's
//! curvature a preview ahead as a feed-forward (its Ackermann angle) and an integral of the
//! lateral error that takes out the offset an understeering car leaves on a steady curve.
//! Paths: a circle (ISO 4138's constant radius) and ISO 3888-1's double lane change.

/// Spacing of a path's points, m.
const DS: f64 = 0.05;

/// A path in the road's plane from the car's start (its CG at the origin heading +x), m.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    pts: Vec<[f64; 2]>,
}

impl Path {
    /// A circle of `radius` m turning left (`left`) or right, tangent to +x at the origin,
    /// `length` m of it.
    pub fn circle(radius: f64, left: bool, length: f64) -> Path {
        let s = if left { 1.0 } else { -1.0 };
        let n = (length / DS).ceil() as usize + 1;
        let pts = (0..n)
            .map(|i| {
                let th = i as f64 * DS / radius;
                [radius * th.sin(), s * radius * (1.0 - th.cos())]
            })
            .collect();
        Path { pts }
    }

    /// ISO 3888-1's double lane change, as a centreline: straight for its first section
    /// (15 m, from `start` m ahead of the origin), over to the offset lane (`offset` m to the
    /// left) through the 30 m second section as a (1 − cos)/2 blend, along it for the 25 m
    /// third section, back through the 25 m fourth, and straight on for the 15 m fifth and
    /// sixth and beyond; `length` m in all.
    pub fn lane_change(start: f64, offset: f64, length: f64) -> Path {
        let blend = |x: f64, a: f64, l: f64| {
            let u = ((x - a) / l).clamp(0.0, 1.0);
            0.5 * (1.0 - (std::f64::consts::PI * u).cos())
        };
        let n = (length / DS).ceil() as usize + 1;
        let pts = (0..n)
            .map(|i| {
                let x = i as f64 * DS;
                let y = offset * (blend(x, start + 15.0, 30.0) - blend(x, start + 70.0, 25.0));
                [x, y]
            })
            .collect();
        Path { pts }
    }

    fn len(&self) -> usize {
        self.pts.len()
    }
}

/// The driver following a path.
#[derive(Debug, Clone, PartialEq)]
pub struct PathDriver {
    pub path: Path,
    /// Preview time of the curvature feed-forward, s.
    pub preview_s: f64,
    /// Integral gain on the lateral error, rad/(m·s).
    pub integral_gain: f64,
    /// The path point nearest the front axle last time, and the error's integral (m·s).
    near: usize,
    integral: f64,
}

impl PathDriver {
    pub fn new(path: Path, preview_s: f64) -> PathDriver {
        PathDriver {
            path,
            preview_s,
            integral_gain: 0.02,
            near: 0,
            integral: 0.0,
        }
    }

    /// Back to the path's start.
    pub fn reset(&mut self) {
        self.near = 0;
        self.integral = 0.0;
    }

    /// The road-wheel angle (rad, left positive) and the lateral error (m, the path to the
    /// left positive) for the car's front axle centre at `front` (m), heading `psi` (rad) at
    /// `speed` (m/s) with wheelbase `l` (m), over a step of `dt` s: the path's curvature a
    /// preview ahead turned into its Ackermann angle, plus the heading error and
    /// atan(k·e/V) of the front axle's lateral error (Stanley's controller, k = 2 1/s), plus
    /// the error's integral.
    pub fn steer(&mut self, front: [f64; 2], psi: f64, speed: f64, l: f64, dt: f64) -> (f64, f64) {
        let pts = &self.path.pts;
        let n = self.path.len();
        let d2 = |i: usize| (pts[i][0] - front[0]).powi(2) + (pts[i][1] - front[1]).powi(2);
        // The nearest point, searched forward from the last one.
        let mut i = self.near;
        while i + 1 < n && d2(i + 1) <= d2(i) {
            i += 1;
        }
        self.near = i;
        let (i0, i1) = (i.saturating_sub(1), (i + 1).min(n - 1));
        let tangent = (pts[i1][1] - pts[i0][1]).atan2(pts[i1][0] - pts[i0][0]);
        let (c, s) = (psi.cos(), psi.sin());
        let error = -(pts[i][0] - front[0]) * s + (pts[i][1] - front[1]) * c;
        self.integral += error * dt;
        // The path's curvature a preview ahead (over ±1 m).
        let ahead = ((speed.abs() * self.preview_s / DS) as usize).max(1);
        let k = (i + ahead).min(n - 1);
        let w = (1.0 / DS) as usize;
        let (a, b) = (k.saturating_sub(w), (k + w).min(n - 1));
        let heading = |j: usize, jj: usize| (pts[jj][1] - pts[j][1]).atan2(pts[jj][0] - pts[j][0]);
        let kappa = if b > a + 1 {
            let m = (a + b) / 2;
            let turn = heading(m, b) - heading(a, m);
            let turn = (turn + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            turn / ((b - a) as f64 * DS * 0.5)
        } else {
            0.0
        };
        let mut dpsi = tangent - psi;
        dpsi =
            (dpsi + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
        let v = speed.abs().max(1.0);
        let delta = (l * kappa).atan()
            + dpsi
            + (2.0 * error / v).atan()
            + self.integral_gain * self.integral;
        (delta, error)
    }
}
