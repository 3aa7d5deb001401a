//! Rubber bushings: a joint made compliant by one or more six-axis spring-dampers between its
//! two links, each in its own frame (x along its axis), with radial, axial, conical and
//! torsional rates (Chrono::Vehicle's `ChVehicleBushingData`, Adams' BUSHING). The force law
//! here is the one the statics and both rapier plants use.
//!
//! A bushing's deflection is the pose of its frame on the second link relative to its frame on
//! the first: the translation `d` (m, in the first link's bushing axes) and the rotation split
//! into a twist θ about the axis (rad, torsional) and a swing σ about a radial direction (rad,
//! conical). Both frames coincide at the design position: that is the bushing's rest.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};

use super::curve::Curve;

/// The four directions of a bushing, each with its own law.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// Translation perpendicular to the axis (axisymmetric), N against m.
    Radial,
    /// Translation along the axis, N against m.
    Axial,
    /// Rotation about a radial direction (axisymmetric), N·m against rad.
    Conical,
    /// Rotation about the axis, N·m against rad.
    Torsional,
}

impl Direction {
    pub const ALL: [Direction; 4] = [
        Direction::Radial,
        Direction::Axial,
        Direction::Conical,
        Direction::Torsional,
    ];
    /// The attribute's name in a `<wb:bushing>`.
    pub fn name(self) -> &'static str {
        match self {
            Direction::Radial => "radial",
            Direction::Axial => "axial",
            Direction::Conical => "conical",
            Direction::Torsional => "torsional",
        }
    }
    /// The rate's unit.
    pub fn unit(self) -> &'static str {
        match self {
            Direction::Radial | Direction::Axial => "N/m",
            Direction::Conical | Direction::Torsional => "N·m/rad",
        }
    }
    /// The damping coefficient's unit.
    pub fn damping_unit(self) -> &'static str {
        match self {
            Direction::Radial | Direction::Axial => "N·s/m",
            Direction::Conical | Direction::Torsional => "N·m·s/rad",
        }
    }
    pub fn index(self) -> usize {
        self as usize
    }
    /// The direction an attribute name (`radial` …) gives.
    pub fn from_name(name: &str) -> Option<Direction> {
        Direction::ALL.into_iter().find(|d| d.name() == name)
    }
}

/// What a bushing makes compliant.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bushed {
    /// A joint of the tree (index into `Mechanism::joints`).
    Joint(usize),
    /// A loop closure (index into `Mechanism::loops`).
    Loop(usize),
}

/// A rubber bushing between two links.
#[derive(Debug, Clone)]
pub struct Bushing {
    pub name: String,
    pub at: Bushed,
    /// The first link (the joint's parent, the loop's `link1`) and the second.
    pub link1: usize,
    pub link2: usize,
    /// The bushing's centre, world frame at design, m.
    pub point: Vector3<f64>,
    /// Its axis, unit, world frame at design (a revolute joint's axis).
    pub axis: Vector3<f64>,
    /// Force (N) against deflection (m), moment (N·m) against angle (rad), per
    /// [`Direction`] in its order, as |F| against |x| (symmetric); `None`: a free direction
    /// (one the joint itself leaves free, e.g. a revolute's torsion, a ball's rotations).
    pub rates: [Option<Curve>; 4],
    /// Damping per [`Direction`]: N·s/m (radial, axial), N·m·s/rad (conical, torsional).
    pub damping: [f64; 4],
}

/// A bushing's deflection from rest: translation (m) in the first link's bushing axes (x the
/// axis), twist about the axis (rad) and swing (rad, a rotation vector perpendicular to the
/// axis, in the same axes).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize)]
pub struct Deflection {
    pub translation: [f64; 3],
    pub twist: f64,
    pub swing: [f64; 3],
}

impl Deflection {
    /// Radial deflection (m), axial (m), conical angle (rad), twist (rad): the four
    /// directions' magnitudes (axial and twist signed).
    pub fn directions(&self) -> [f64; 4] {
        let t = self.translation;
        [
            t[1].hypot(t[2]),
            t[0],
            (self.swing[1]).hypot(self.swing[2]),
            self.twist,
        ]
    }
}

/// A bushing's force on its second link, the first's the opposite: force (N) and moment
/// (N·m), world axes, acting at the second link's bushing centre.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Wrench {
    pub force: Vector3<f64>,
    pub moment: Vector3<f64>,
}

/// An orthonormal frame whose first column is `axis` (unit).
pub fn frame_of(axis: &Vector3<f64>) -> Matrix3<f64> {
    let x = axis.normalize();
    let helper = if x.z.abs() < 0.9 {
        Vector3::z()
    } else {
        Vector3::x()
    };
    let y = helper.cross(&x).normalize();
    let z = x.cross(&y);
    Matrix3::from_columns(&[x, y, z])
}

/// An odd extension of a curve given for |x|: F(−x) = −F(x).
fn odd(c: &Curve, x: f64) -> f64 {
    x.signum() * c.force(x.abs())
}

impl Bushing {
    /// The bushing's axes at design (columns: axis, then two radial directions), world.
    pub fn design_frame(&self) -> Matrix3<f64> {
        frame_of(&self.axis)
    }

    /// The deflection when the first link has moved by (`r1`, `t1`) and the second by
    /// (`r2`, `t2`) from design (a point p at design is now r·p + t).
    pub fn deflection(
        &self,
        (r1, t1): (&Rotation3<f64>, &Vector3<f64>),
        (r2, t2): (&Rotation3<f64>, &Vector3<f64>),
    ) -> Deflection {
        let e = self.design_frame();
        let e1 = r1.matrix() * e;
        let (p1, p2) = (r1 * self.point + t1, r2 * self.point + t2);
        let d = e1.transpose() * (p2 - p1);
        // The second frame relative to the first, in the first's bushing axes.
        let rel = e.transpose() * (r1.inverse() * r2).matrix() * e;
        let q = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(rel));
        let (w, x) = (q.w, q.i);
        let n = w.hypot(x);
        let (twist, swing) = if n < 1e-12 {
            // A half turn about a radial axis: no twist to speak of.
            (0.0, q.scaled_axis())
        } else {
            let t =
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(w / n, x / n, 0.0, 0.0));
            let s = q * t.inverse();
            (2.0 * (x / n).atan2(w / n), s.scaled_axis())
        };
        // Twist in (−π, π].
        let twist = if twist > std::f64::consts::PI {
            twist - 2.0 * std::f64::consts::PI
        } else if twist <= -std::f64::consts::PI {
            twist + 2.0 * std::f64::consts::PI
        } else {
            twist
        };
        Deflection {
            translation: [d.x, d.y, d.z],
            twist,
            swing: [swing.x, swing.y, swing.z],
        }
    }

    /// The elastic force and moment on the second link at its bushing centre for a
    /// deflection, in the first link's bushing axes (x the axis). Free directions give none.
    pub fn local_wrench(&self, d: &Deflection) -> (Vector3<f64>, Vector3<f64>) {
        let [radial, axial, conical, torsional] = &self.rates;
        let t = d.translation;
        let mut f = Vector3::zeros();
        if let Some(c) = axial {
            f.x = -odd(c, t[0]);
        }
        if let Some(c) = radial {
            let r = t[1].hypot(t[2]);
            if r > 0.0 {
                let fr = c.force(r);
                f.y = -fr * t[1] / r;
                f.z = -fr * t[2] / r;
            }
        }
        let mut m = Vector3::zeros();
        if let Some(c) = torsional {
            m.x = -odd(c, d.twist);
        }
        if let Some(c) = conical {
            let s = d.swing[1].hypot(d.swing[2]);
            if s > 0.0 {
                let ms = c.force(s);
                m.y = -ms * d.swing[1] / s;
                m.z = -ms * d.swing[2] / s;
            }
        }
        (f, m)
    }

    /// The elastic wrench on the second link (world axes) for the links' motions from design.
    pub fn wrench(
        &self,
        m1: (&Rotation3<f64>, &Vector3<f64>),
        m2: (&Rotation3<f64>, &Vector3<f64>),
    ) -> Wrench {
        let d = self.deflection(m1, m2);
        let (f, m) = self.local_wrench(&d);
        let e1 = m1.0.matrix() * self.design_frame();
        Wrench {
            force: e1 * f,
            moment: e1 * m,
        }
    }

    /// The damping force and moment on the second link (world axes) for the second link's
    /// velocity relative to the first at its bushing centre (m/s) and their relative angular
    /// velocity (rad/s), world; `r1` the first link's rotation from design (its bushing axes).
    pub fn damping_wrench(
        &self,
        r1: &Rotation3<f64>,
        v_rel: &Vector3<f64>,
        w_rel: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let e1 = r1.matrix() * self.design_frame();
        let (vl, wl) = (e1.transpose() * v_rel, e1.transpose() * w_rel);
        let [cr, ca, cc, ct] = self.damping;
        let f = Vector3::new(-ca * vl.x, -cr * vl.y, -cr * vl.z);
        let m = Vector3::new(-ct * wl.x, -cc * wl.y, -cc * wl.z);
        (e1 * f, e1 * m)
    }

    /// Potential energy stored at a deflection, J.
    pub fn energy(&self, d: &Deflection) -> f64 {
        let [radial, axial, conical, torsional] = &self.rates;
        let dirs = d.directions();
        let e = |c: &Option<Curve>, x: f64| c.as_ref().map_or(0.0, |c| c.energy(x.abs()));
        e(radial, dirs[0]) + e(axial, dirs[1]) + e(conical, dirs[2]) + e(torsional, dirs[3])
    }

    /// The small-deflection rate of a direction (N/m or N·m/rad; 0 when free).
    pub fn rate(&self, dir: Direction) -> f64 {
        self.rates[dir.index()]
            .as_ref()
            .map_or(0.0, |c| c.slope(0.0))
    }

    /// The same with every rate and damping scaled by `s` (a design study's free variable, a
    /// property test's halving).
    pub fn scaled(&self, s: f64) -> Bushing {
        Bushing {
            rates: self
                .rates
                .clone()
                .map(|c| c.as_ref().map(|c| scale_curve(c, s))),
            damping: self.damping.map(|c| c * s),
            ..self.clone()
        }
    }

    /// The same with one direction's rate (its whole curve: a table's forces) and its damping
    /// scaled by `s` (a design study's free rate: the rubber's loss factor kept); a free
    /// direction stays free.
    pub fn scaled_direction(&self, dir: Direction, s: f64) -> Bushing {
        let mut b = self.clone();
        let i = dir.index();
        b.rates[i] = self.rates[i].as_ref().map(|c| scale_curve(c, s));
        b.damping[i] *= s;
        b
    }
}

/// A rate's curve with its forces (moments) scaled by `s`.
fn scale_curve(c: &Curve, s: f64) -> Curve {
    match c {
        Curve::Rate(k) => Curve::Rate(k * s),
        Curve::Table(t) => Curve::Table(t.iter().map(|&(x, f)| (x, f * s)).collect()),
    }
}
