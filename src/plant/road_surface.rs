//! The road as a surface under one wheel: a parry3d heightfield strip that moves under the
//! wheel at the driving speed (−x, the car standing still in its own frame). A ball of the
//! tyre's radius finds where the road touches it and the road's normal there, so short bumps
//! are enveloped by the radius; the tyre itself is a thin disc: its force acts along that
//! normal at the rim's point furthest along it, and its deflection is the disc's (the ball's
//! less r(1 − cos γₙ), γₙ the wheel's camber to the normal), so on level road it is the
//! post's exactly. A window of the road around the wheel is laid anew ahead of it as it
//! advances, so a run of any length stays on the road.

use rapier3d_f64::parry::{
    shape::{Ball, HeightField},
    utils::Array2,
};

use crate::road::WheelRoad;

type V = rapier3d_f64::math::Vector;

/// Cell length of the road surface along the road, m.
const DX: f64 = 0.002;
/// Road length a window holds ahead of the wheel, m.
const AHEAD: f64 = 200.0;
/// Road length a window keeps behind the wheel, m.
const BEHIND: f64 = 2.0;
/// The strip's width across the road, m.
const WIDTH: f64 = 1.0;
/// A new window is laid when the wheel comes this close to the end of the old one, m.
const RELAY: f64 = 10.0;

/// The tyre touching the surface: the disc's deflection (m, positive in contact), the unit
/// normal out of the road and the rim's point furthest along it (world).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Touch {
    pub depth: f64,
    pub normal: V,
    pub point: V,
}

/// One wheel's strip of road and the tyre's contact with it.
#[derive(Clone)]
pub struct RoadSurface {
    hf: HeightField,
    /// Road coordinate ξ (m) at the heightfield's centre, and the last one it holds.
    xi_centre: f64,
    xi_end: f64,
    /// Driving speed, m/s.
    speed: f64,
    /// Where road coordinate ξ = speed·t lies, world x and y (the wheel centre when laid), m.
    x: f64,
    y: f64,
    /// The road's height at zero profile, m (the post's static level).
    z0: f64,
    /// Which of the road's wheel tracks this strip carries.
    wheel: usize,
    ball: Ball,
    /// Time of the state, s, and the contact then.
    t: f64,
    now: Option<Touch>,
    /// Why the wheel is off its road at the state, if it is.
    lost: Option<String>,
    /// The deflection at the last query and its rate over the last step (m, m/s).
    last_depth: f64,
    last_rate: f64,
}

impl RoadSurface {
    /// The strip for track `wheel` of `road` (driven at `speed` m/s), at height `z0` m for a
    /// zero profile, under a wheel of `radius` m centred at `centre` with its spin axis `axis`
    /// (world, unit) at t = 0.
    pub fn new(
        road: &WheelRoad,
        wheel: usize,
        speed: f64,
        z0: f64,
        radius: f64,
        centre: V,
        axis: V,
    ) -> Result<Self, String> {
        let mut s = RoadSurface {
            hf: HeightField::new(Array2::new(2, 2, vec![0.0; 4]), V::new(1.0, 1.0, 1.0)),
            xi_centre: 0.0,
            xi_end: f64::NEG_INFINITY,
            speed,
            x: centre.x,
            y: centre.y,
            z0,
            wheel,
            ball: Ball::new(radius),
            t: 0.0,
            now: None,
            lost: None,
            last_depth: f64::NAN,
            last_rate: 0.0,
        };
        s.lay(road, 0.0);
        s.now = s.query(centre, axis)?;
        s.last_depth = s.now.map_or(0.0, |c| c.depth);
        Ok(s)
    }

    /// Lay the window from [`BEHIND`] behind road coordinate `xi` to [`AHEAD`] in front: 2 mm
    /// cells on the fixed grid ξ = k·dx (so windows laid at different times agree where they
    /// overlap), 1 m wide.
    fn lay(&mut self, road: &WheelRoad, xi: f64) {
        let k0 = ((xi - BEHIND) / DX).floor() as i64;
        let n = (AHEAD / DX).ceil() as usize + 1;
        let xi0 = k0 as f64 * DX;
        let m = road.wheel_count();
        let (mut z, mut v) = (vec![0.0; m], vec![0.0; m]);
        // Rows advance along the heightfield's local z (world −y), columns along x; the
        // array is column-major, element (i, j) at j·nrows + i.
        let mut cm = vec![0.0; 2 * n];
        for j in 0..n {
            let xi = (k0 + j as i64) as f64 * DX;
            road.sample(xi / self.speed, false, &mut z, &mut v);
            let h = self.z0 + z[self.wheel];
            cm[2 * j] = h;
            cm[2 * j + 1] = h;
        }
        let len = (n - 1) as f64 * DX;
        self.hf = HeightField::new(Array2::new(2, n, cm), V::new(len, 1.0, WIDTH));
        self.xi_centre = xi0 + 0.5 * len;
        self.xi_end = xi0 + len;
    }

    fn query(&self, centre: V, axis: V) -> Result<Option<Touch>, String> {
        use rapier3d_f64::math::{Pose, Rotation};
        let hf_pose = Pose::from_parts(
            V::new(self.x + self.xi_centre - self.speed * self.t, self.y, 0.0),
            Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2),
        );
        let ball_pose = Pose::from_translation(centre);
        let c =
            rapier3d_f64::parry::query::contact(&hf_pose, &self.hf, &ball_pose, &self.ball, 0.0)
                .map_err(|e| format!("the tyre–road contact query failed: {e:?}"))?;
        let Some(c) = c.filter(|c| c.dist < 0.0) else {
            return Ok(None);
        };
        // The rim's point furthest along −n: the wheel plane's direction nearest to it.
        let n = c.normal1;
        let down = -n - axis * axis.dot(-n);
        let cos_g = down.length();
        if cos_g < 1e-6 {
            return Ok(None);
        }
        let r = self.ball.radius;
        let depth = -c.dist - r * (1.0 - cos_g);
        Ok((depth > 0.0).then_some(Touch {
            depth,
            normal: n,
            point: centre + down / cos_g * r,
        }))
    }

    /// Move to time `t` (s), `h` s after the last state, the wheel centred at `centre` with its
    /// spin axis `axis` (world): lay the road ahead when the wheel nears the window's end and
    /// query the contact.
    pub fn advance(
        &mut self,
        road: &WheelRoad,
        t: f64,
        h: f64,
        centre: V,
        axis: V,
    ) -> Result<(), String> {
        self.t = t;
        let xi = self.speed * t;
        if xi > self.xi_end - RELAY {
            self.lay(road, xi);
        }
        self.now = self.query(centre, axis)?;
        self.lost = self.find_lost(road, centre);
        let depth = self.now.map_or(0.0, |c| c.depth);
        self.last_rate = (depth - self.last_depth) / h;
        self.last_depth = depth;
        Ok(())
    }

    /// The contact now, if the tyre touches.
    pub fn touch(&self) -> Option<Touch> {
        self.now
    }

    /// The tyre's force on the wheel along the normal, its point and its size (N), for a tyre
    /// of `stiffness` N/m and `damping` N·s/m with its deflection taken `lead` s ahead (the
    /// deflection rate of the last step); none when the tyre is off the road.
    pub fn force(&self, stiffness: f64, damping: f64, lead: f64) -> Option<(V, V, f64)> {
        let c = self.now?;
        let rate = self.last_rate;
        let f = (stiffness * (c.depth + rate * lead) + damping * rate).max(0.0);
        Some((c.normal * f, c.point, f))
    }

    /// Why the wheel is no longer on its road at the last state, if it is not: off the strip
    /// sideways, or below the road by more than the tyre's radius (fallen through).
    pub fn lost(&self) -> Option<&str> {
        self.lost.as_deref()
    }

    fn find_lost(&self, road: &WheelRoad, centre: V) -> Option<String> {
        let off = (centre.y - self.y).abs();
        if off > 0.5 * WIDTH {
            return Some(format!(
                "left its road strip sideways ({off:.3} m from its track, the strip {WIDTH} m wide)"
            ));
        }
        let m = road.wheel_count();
        let (mut z, mut v) = (vec![0.0; m], vec![0.0; m]);
        let xi = self.speed * self.t + centre.x - self.x;
        road.sample(xi / self.speed, false, &mut z, &mut v);
        let r = self.ball.radius;
        let sink = self.z0 + z[self.wheel] - (centre.z - r);
        (sink > r).then(|| {
            format!(
                "is {sink:.3} m below the road surface, more than the tyre radius {r} m: it fell \
                 through the road"
            )
        })
    }
}
