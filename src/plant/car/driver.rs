//! A path-following driver: pure pursuit (the road-wheel angle that puts the rear axle's
//! centre on an arc through a point of the path one preview distance ahead,
//! δ = atan(2 L sin η / L_d)) with an integral of the lateral error that takes out the offset
//! an understeering car leaves on a steady curve. Paths: a circle (ISO 4138's constant
//! radius) and ISO 3888-1's double lane change.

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
    /// Preview time, s (the preview distance is the speed times it, at least 5 m).
    pub preview_s: f64,
    /// Integral gain on the lateral error, rad/(m·s).
    pub integral_gain: f64,
    /// The path point nearest the rear axle last time, and the error's integral (m·s).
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
    /// left positive) for the rear axle's centre at `p` (m), the car heading `psi` (rad) at
    /// `speed` (m/s) with wheelbase `l` (m), over a step of `dt` s.
    pub fn steer(&mut self, p: [f64; 2], psi: f64, speed: f64, l: f64, dt: f64) -> (f64, f64) {
        let pts = &self.path.pts;
        let d2 = |i: usize| (pts[i][0] - p[0]).powi(2) + (pts[i][1] - p[1]).powi(2);
        // The nearest point, searched forward from the last one.
        let mut i = self.near;
        while i + 1 < self.path.len() && d2(i + 1) <= d2(i) {
            i += 1;
        }
        self.near = i;
        let (c, s) = (psi.cos(), psi.sin());
        let to_car = |q: [f64; 2]| {
            let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
            (dx * c + dy * s, -dx * s + dy * c)
        };
        let error = to_car(pts[i]).1;
        self.integral += error * dt;
        let ld = (speed.abs() * self.preview_s).max(5.0);
        let j = (i..self.path.len())
            .find(|&j| d2(j) >= ld * ld)
            .unwrap_or(self.path.len() - 1);
        let (fx, fy) = to_car(pts[j]);
        let eta = fy.atan2(fx);
        let ld_now = fx.hypot(fy).max(1e-6);
        let delta = (2.0 * l * eta.sin() / ld_now).atan() + self.integral_gain * self.integral;
        (delta, error)
    }
}
