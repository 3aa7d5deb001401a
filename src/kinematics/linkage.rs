//! The double-wishbone linkage solved from its hardpoints by Newton's method on the
//! loop-closure equations, independent of the rapier path.
//!
//! With the chassis fixed, the lower arm turns by θ_L about LCA_F–LCA_B, the upper arm by θ_U
//! about UCA_F–UCA_B, and the upright is the rigid body through the three points LCA_U,
//! UCA_U and TIEROD_U. Unknowns θ_U and the tie-rod end T solve
//!   |UCA_U(θ_U) − LCA_U(θ_L)| = d_LU,  |T − TIEROD_C| = d_T,
//!   |T − LCA_U(θ_L)| = d_LT,  |T − UCA_U(θ_U)| = d_UT,
//! and θ_L is found so that the wheel centre reaches the wanted travel. Angles are reported
//! for a left wheel (ISO 8855): camber positive top out, toe positive toe-in, caster
//! positive with the upper ball joint behind the lower, KPI positive with it inboard.

use nalgebra::{Matrix3, Matrix4, Rotation3, Unit, Vector3, Vector4};

use crate::model::mechanism::{HardpointId, Mechanism, Rate};

/// The hardpoints the solver needs, world frame at design, m.
#[derive(Debug, Clone)]
pub struct Geometry {
    pub lca_f: Vector3<f64>,
    pub lca_b: Vector3<f64>,
    pub lca_u: Vector3<f64>,
    pub uca_f: Vector3<f64>,
    pub uca_b: Vector3<f64>,
    pub uca_u: Vector3<f64>,
    pub tierod_c: Vector3<f64>,
    pub tierod_u: Vector3<f64>,
    pub spindle: Vector3<f64>,
    /// Wheel spin axis at design (unit, outboard).
    pub spin_axis: Vector3<f64>,
    pub tire_radius: f64,
    /// Coilover ends (chassis, lower arm) and spring rate at the spring, when known.
    pub spring: Option<(Vector3<f64>, Vector3<f64>)>,
    pub spring_rate: Option<Rate>,
    /// The steering rack's unit axis (world, at design), when the tie rod's inner ball
    /// rides on one: TIEROD_C moves by `rack·axis`.
    pub rack_axis: Option<Vector3<f64>>,
}

impl Geometry {
    /// Read the geometry from a mechanism's hardpoints; the error names the missing one.
    pub fn from_mechanism(m: &Mechanism) -> Result<Geometry, String> {
        let hp = |h: HardpointId| {
            m.hardpoint_at(h)
                .ok_or_else(|| format!("the URDF has no hardpoint {h} (needed for kinematics)"))
        };
        let tire = m.tire.as_ref().ok_or("the URDF has no <wb:tire>")?;
        let spin = m
            .parent_joint(tire.link)
            .map(|j| j.axis)
            .ok_or("the tyre's link has no joint")?;
        let spin = if spin.y < 0.0 { -spin } else { spin };
        Ok(Geometry {
            lca_f: hp(HardpointId::LcaF)?,
            lca_b: hp(HardpointId::LcaB)?,
            lca_u: hp(HardpointId::LcaU)?,
            uca_f: hp(HardpointId::UcaF)?,
            uca_b: hp(HardpointId::UcaB)?,
            uca_u: hp(HardpointId::UcaU)?,
            tierod_c: hp(HardpointId::TierodC)?,
            tierod_u: hp(HardpointId::TierodU)?,
            spindle: hp(HardpointId::Spindle)?,
            spin_axis: spin.normalize(),
            tire_radius: tire.radius,
            spring: m.coilover.as_ref().map(|c| (c.line.point1, c.line.point2)),
            spring_rate: m.coilover.as_ref().map(|c| c.rate),
            rack_axis: m.rack.map(|j| m.joints[j].axis.normalize()),
        })
    }

    /// A hardpoint the solver uses, by id (`None` for the spring's and shock's ends, which
    /// are lines here, not points the linkage is solved for).
    pub fn point(&self, h: HardpointId) -> Option<Vector3<f64>> {
        self.point_ref(h).copied()
    }

    /// The same, to move it (a design study changes the geometry through this).
    pub fn point_mut(&mut self, h: HardpointId) -> Option<&mut Vector3<f64>> {
        Some(match h {
            HardpointId::LcaF => &mut self.lca_f,
            HardpointId::LcaB => &mut self.lca_b,
            HardpointId::LcaU => &mut self.lca_u,
            HardpointId::UcaF => &mut self.uca_f,
            HardpointId::UcaB => &mut self.uca_b,
            HardpointId::UcaU => &mut self.uca_u,
            HardpointId::TierodC => &mut self.tierod_c,
            HardpointId::TierodU => &mut self.tierod_u,
            HardpointId::Spindle => &mut self.spindle,
            HardpointId::SpringC
            | HardpointId::SpringA
            | HardpointId::ShockC
            | HardpointId::ShockA => return None,
        })
    }

    fn point_ref(&self, h: HardpointId) -> Option<&Vector3<f64>> {
        Some(match h {
            HardpointId::LcaF => &self.lca_f,
            HardpointId::LcaB => &self.lca_b,
            HardpointId::LcaU => &self.lca_u,
            HardpointId::UcaF => &self.uca_f,
            HardpointId::UcaB => &self.uca_b,
            HardpointId::UcaU => &self.uca_u,
            HardpointId::TierodC => &self.tierod_c,
            HardpointId::TierodU => &self.tierod_u,
            HardpointId::Spindle => &self.spindle,
            HardpointId::SpringC
            | HardpointId::SpringA
            | HardpointId::ShockC
            | HardpointId::ShockA => return None,
        })
    }
}

/// The solved position of the linkage at one lower-arm angle.
#[derive(Debug, Clone)]
pub struct Pose {
    pub theta_lower: f64,
    pub theta_upper: f64,
    pub lca_u: Vector3<f64>,
    pub uca_u: Vector3<f64>,
    pub tierod_u: Vector3<f64>,
    /// Upright rotation from design.
    pub rot: Rotation3<f64>,
    pub spindle: Vector3<f64>,
    pub spin_axis: Vector3<f64>,
    /// Spring end on the lower arm.
    pub spring_a: Option<Vector3<f64>>,
    /// Rack travel from design, m (along the rack's axis).
    pub rack: f64,
}

/// Camber (deg) of a left wheel from its outboard spin axis.
pub fn camber_deg(axis: &Vector3<f64>) -> f64 {
    -axis.z.clamp(-1.0, 1.0).asin().to_degrees()
}

/// Toe (deg, toe-in positive) of a left wheel from its outboard spin axis.
pub fn toe_deg(axis: &Vector3<f64>) -> f64 {
    let d = axis.cross(&Vector3::z());
    -d.y.atan2(d.x).to_degrees()
}

/// Contact point: the lowest point of the wheel's rim circle.
pub fn contact_point(centre: &Vector3<f64>, axis: &Vector3<f64>, radius: f64) -> Vector3<f64> {
    let down = Vector3::z() - axis * axis.z;
    centre - down.normalize() * radius
}

/// The construction lines an engineer draws on a double wishbone, world frame, m: in the
/// front view (the plane x = wheel centre x) the two arm lines meet at the instant centre, and
/// the line from the contact patch through it meets the car's centreline (y = 0) at the roll
/// centre; the kingpin axis (LCA_U → UCA_U) meets the ground plane through the contact point.
#[derive(Debug, Clone, PartialEq)]
pub struct Construction {
    /// Where each arm's chassis axis crosses the front-view plane (lower, upper).
    pub lower_axis: Vector3<f64>,
    pub upper_axis: Vector3<f64>,
    pub lca_u: Vector3<f64>,
    pub uca_u: Vector3<f64>,
    /// None when the arms are parallel in front view.
    pub instant_centre: Option<Vector3<f64>>,
    pub roll_centre: Option<Vector3<f64>>,
    pub contact: Vector3<f64>,
    pub kingpin_ground: Vector3<f64>,
    /// Side view (the plane y = wheel centre y): where the arms' pivot axes, projected, meet:
    /// the side-view instant centre; None when they are parallel.
    pub side_instant_centre: Option<Vector3<f64>>,
    /// The pivot axes' ends in the side view (lower F, lower B, upper F, upper B).
    pub side_pivots: [Vector3<f64>; 4],
    /// Angle of the line from the contact patch to the side-view instant centre above the
    /// ground, deg (positive rising toward the centre; 0 when there is none): the anti-dive
    /// (front, braking) or anti-lift angle of the geometry.
    pub side_view_angle_deg: f64,
}

fn line_intersection(
    p1: (f64, f64),
    p2: (f64, f64),
    q1: (f64, f64),
    q2: (f64, f64),
) -> Option<(f64, f64)> {
    let (d1, d2) = ((p2.0 - p1.0, p2.1 - p1.1), (q2.0 - q1.0, q2.1 - q1.1));
    let den = d1.0 * d2.1 - d1.1 * d2.0;
    if den.abs() < 1e-14 {
        return None;
    }
    let t = ((q1.0 - p1.0) * d2.1 - (q1.1 - p1.1) * d2.0) / den;
    Some((p1.0 + t * d1.0, p1.1 + t * d1.1))
}

impl Construction {
    /// At a solved pose of the linkage with the chassis at design.
    pub fn at(g: &Geometry, p: &Pose) -> Construction {
        Construction::of(
            [g.lca_f, g.lca_b, g.uca_f, g.uca_b],
            &p.lca_u,
            &p.uca_u,
            &p.spindle,
            &p.spin_axis,
            g.tire_radius,
        )
    }

    /// From the chassis pivots [LCA_F, LCA_B, UCA_F, UCA_B], the ball joints, the wheel centre
    /// and spin axis (all where they are now) and the tyre radius.
    pub fn of(
        pivots: [Vector3<f64>; 4],
        lca_u: &Vector3<f64>,
        uca_u: &Vector3<f64>,
        spindle: &Vector3<f64>,
        spin_axis: &Vector3<f64>,
        radius: f64,
    ) -> Construction {
        let x0 = spindle.x;
        let at_x = |a: &Vector3<f64>, b: &Vector3<f64>| {
            let d = b - a;
            let s = if d.x.abs() > 1e-12 {
                (x0 - a.x) / d.x
            } else {
                0.0
            };
            a + d * s
        };
        let (lo, up) = (at_x(&pivots[0], &pivots[1]), at_x(&pivots[2], &pivots[3]));
        let c = contact_point(spindle, spin_axis, radius);
        let yz = |v: &Vector3<f64>| (v.y, v.z);
        let ic = line_intersection(yz(&lo), yz(lca_u), yz(&up), yz(uca_u));
        let rc = ic.and_then(|ic| line_intersection(yz(&c), ic, (0.0, 0.0), (0.0, 1.0)));
        let k = uca_u - lca_u;
        let kingpin_ground = lca_u + k * ((c.z - lca_u.z) / k.z);
        let y0 = spindle.y;
        let side = pivots.map(|p| Vector3::new(p.x, y0, p.z));
        let xz = |v: &Vector3<f64>| (v.x, v.z);
        let svic = line_intersection(xz(&side[0]), xz(&side[1]), xz(&side[2]), xz(&side[3]))
            .map(|(x, z)| Vector3::new(x, y0, z));
        let side_view_angle_deg = svic.map_or(0.0, |s| {
            let (dx, dz) = ((s.x - c.x).abs(), s.z - c.z);
            dz.atan2(dx).to_degrees()
        });
        Construction {
            side_instant_centre: svic,
            side_pivots: side,
            side_view_angle_deg,
            lower_axis: lo,
            upper_axis: up,
            lca_u: *lca_u,
            uca_u: *uca_u,
            instant_centre: ic.map(|(y, z)| Vector3::new(x0, y, z)),
            roll_centre: rc.map(|(y, z)| Vector3::new(x0, y, z)),
            contact: c,
            kingpin_ground,
        }
    }
}

fn rotate_about(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>, theta: f64) -> Vector3<f64> {
    let axis = Unit::new_normalize(a - b);
    a + Rotation3::from_axis_angle(&axis, theta) * (p - a)
}

/// Orthonormal frame from three points (for the upright's rotation).
fn frame(p0: &Vector3<f64>, p1: &Vector3<f64>, p2: &Vector3<f64>) -> Matrix3<f64> {
    let e1 = (p1 - p0).normalize();
    let e2 = (p2 - p0 - e1 * e1.dot(&(p2 - p0))).normalize();
    let e3 = e1.cross(&e2);
    Matrix3::from_columns(&[e1, e2, e3])
}

/// The Newton solver of the loop closures.
pub struct Solver {
    pub g: Geometry,
    d_lu: f64,
    d_t: f64,
    d_lt: f64,
    d_ut: f64,
    design_frame: Matrix3<f64>,
    /// Last solution (θ_U, T) as the next initial guess.
    guess: Vector4<f64>,
    /// Rack travel, m (0 without a rack).
    rack: f64,
}

impl Solver {
    pub fn new(g: Geometry) -> Self {
        let design_frame = frame(&g.lca_u, &g.uca_u, &g.tierod_u);
        Solver {
            d_lu: (g.uca_u - g.lca_u).norm(),
            d_t: (g.tierod_u - g.tierod_c).norm(),
            d_lt: (g.tierod_u - g.lca_u).norm(),
            d_ut: (g.tierod_u - g.uca_u).norm(),
            design_frame,
            guess: Vector4::new(0.0, g.tierod_u.x, g.tierod_u.y, g.tierod_u.z),
            g,
            rack: 0.0,
        }
    }

    /// Set the rack travel (m along the rack's axis) for the next solves; an error when the
    /// corner has no rack.
    pub fn set_rack(&mut self, rack: f64) -> Result<(), String> {
        if self.g.rack_axis.is_none() && rack != 0.0 {
            return Err("the corner has no steering rack (<wb:rack>)".into());
        }
        self.rack = rack;
        Ok(())
    }

    /// The tie rod's inner ball at the current rack travel.
    pub fn tierod_c(&self) -> Vector3<f64> {
        self.g.tierod_c + self.g.rack_axis.unwrap_or_else(Vector3::zeros) * self.rack
    }

    fn residual(&self, l: &Vector3<f64>, x: &Vector4<f64>) -> Vector4<f64> {
        let u = rotate_about(&self.g.uca_u, &self.g.uca_f, &self.g.uca_b, x[0]);
        let t = Vector3::new(x[1], x[2], x[3]);
        Vector4::new(
            (u - l).norm() - self.d_lu,
            (t - self.tierod_c()).norm() - self.d_t,
            (t - l).norm() - self.d_lt,
            (t - u).norm() - self.d_ut,
        )
    }

    /// Solve the linkage at lower-arm angle θ_L (rad). Newton with a forward-difference
    /// Jacobian, to |residual| < 1e-13 m.
    pub fn solve_at(&mut self, theta_lower: f64) -> Result<Pose, String> {
        let g = &self.g;
        let l = rotate_about(&g.lca_u, &g.lca_f, &g.lca_b, theta_lower);
        let mut x = self.guess;
        for _ in 0..50 {
            let r = self.residual(&l, &x);
            if r.amax() < 1e-13 {
                break;
            }
            let mut j = Matrix4::zeros();
            for k in 0..4 {
                let mut xp = x;
                let h = super::step::NEWTON;
                xp[k] += h;
                j.set_column(k, &((self.residual(&l, &xp) - r) / h));
            }
            let dx = j
                .lu()
                .solve(&(-r))
                .ok_or("the linkage is at a singular position")?;
            x += dx;
        }
        let r = self.residual(&l, &x);
        if r.iter().any(|x| !x.is_finite()) || r.amax() > 1e-10 {
            return Err(format!("the loop closures do not close at θ_L = {theta_lower:.4} rad (residual {:.2e} m): out of travel", r.amax()));
        }
        self.guess = x;
        Ok(self.pose_at(&[theta_lower, x[0], x[1], x[2], x[3]]))
    }

    /// The linkage's state at a pose: [θ_L, θ_U (rad), tie-rod end T (m, world)].
    pub fn state(p: &Pose) -> [f64; 5] {
        [
            p.theta_lower,
            p.theta_upper,
            p.tierod_u.x,
            p.tierod_u.y,
            p.tierod_u.z,
        ]
    }

    /// The pose a state describes, closed or not (no solving): the upright placed by the
    /// three points LCA_U, UCA_U and T.
    pub fn pose_at(&self, x: &[f64; 5]) -> Pose {
        let g = &self.g;
        let l = rotate_about(&g.lca_u, &g.lca_f, &g.lca_b, x[0]);
        let u = rotate_about(&g.uca_u, &g.uca_f, &g.uca_b, x[1]);
        let t = Vector3::new(x[2], x[3], x[4]);
        let now = frame(&l, &u, &t);
        let rot = Rotation3::from_matrix_unchecked(now * self.design_frame.transpose());
        let spindle = l + rot * (g.spindle - g.lca_u);
        let spring_a = g
            .spring
            .map(|(_, a)| rotate_about(&a, &g.lca_f, &g.lca_b, x[0]));
        Pose {
            theta_lower: x[0],
            theta_upper: x[1],
            lca_u: l,
            uca_u: u,
            tierod_u: t,
            rot,
            spindle,
            spin_axis: rot * g.spin_axis,
            spring_a,
            rack: self.rack,
        }
    }

    /// The equations a pose at wheel travel `travel` (m) satisfies, all zero when it is
    /// solved: the four loop closures (m) and the wheel centre's height above design less
    /// the travel (m). For derivatives by the implicit-function theorem.
    pub fn closure(&self, x: &[f64; 5], travel: f64) -> [f64; 5] {
        let g = &self.g;
        let l = rotate_about(&g.lca_u, &g.lca_f, &g.lca_b, x[0]);
        let r = self.residual(&l, &Vector4::new(x[1], x[2], x[3], x[4]));
        let spindle_z = self.pose_at(x).spindle.z;
        [r[0], r[1], r[2], r[3], spindle_z - g.spindle.z - travel]
    }

    /// Solve at a wheel-centre travel (m, positive up from design) by a secant iteration on θ_L.
    pub fn solve_travel(&mut self, travel: f64) -> Result<Pose, String> {
        let z0 = self.g.spindle.z;
        // dz/dθ about θ_L = 0 for the first secant step (z(0) is the design height only with
        // the rack at its design position).
        let z_at_0 = if self.rack == 0.0 {
            z0
        } else {
            self.solve_at(0.0)?.spindle.z
        };
        let (mut a, mut fa) = (0.0, z_at_0 - z0 - travel);
        let p = self.solve_at(1e-4)?;
        let (mut b, mut fb) = (1e-4, p.spindle.z - z0 - travel);
        for _ in 0..60 {
            if fb.abs() < 1e-12 {
                break;
            }
            let c = b - fb * (b - a) / (fb - fa);
            if !(c.is_finite() && c.abs() < std::f64::consts::PI) {
                return Err(format!(
                    "cannot reach {travel} m of wheel travel (beyond the arms' reach)"
                ));
            }
            let p = self
                .solve_at(c)
                .map_err(|e| format!("cannot reach {travel} m of wheel travel: {e}"))?;
            a = b;
            fa = fb;
            b = c;
            fb = p.spindle.z - z0 - travel;
        }
        let p = self.solve_at(b)?;
        // Written so that a NaN (a travel far beyond the arms' reach) fails too.
        let gap = (p.spindle.z - z0 - travel).abs();
        if gap.is_nan() || gap > 1e-10 {
            return Err(format!(
                "cannot reach {travel} m of wheel travel (beyond the arms' reach)"
            ));
        }
        Ok(p)
    }
}

/// Which mechanism link plays which part in the linkage.
#[derive(Debug, Clone, Copy)]
pub struct Roles {
    pub chassis: usize,
    pub lower: usize,
    pub upper: usize,
    pub upright: usize,
    pub wheel: usize,
    pub tie_rod: Option<usize>,
    /// The steering rack's link (the tie rod's inner ball joint's parent on a rack).
    pub rack: Option<usize>,
}

/// A rigid motion from the design position: p' = rot·p + trans.
#[derive(Debug, Clone, Copy)]
pub struct Motion {
    pub rot: Rotation3<f64>,
    pub trans: Vector3<f64>,
}

impl Motion {
    fn about(pivot: &Vector3<f64>, rot: Rotation3<f64>) -> Motion {
        Motion {
            rot,
            trans: pivot - rot * pivot,
        }
    }
    pub fn apply(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.trans
    }
}

impl Roles {
    /// Find the links from the hardpoints: the arms are the children of the revolute joints
    /// through LCA_F and UCA_F, the upright the child of the ball joint at LCA_U, the tie rod
    /// the child of the ball joint at TIEROD_C, the wheel the tyre's link.
    pub fn find(m: &Mechanism, g: &Geometry) -> Result<Roles, String> {
        use crate::model::mechanism::JointKind;
        let on_axis = |p: &Vector3<f64>| {
            m.joints.iter().find(|j| {
                j.kind == JointKind::Revolute && (p - j.point).cross(&j.axis).norm() <= 1e-4
            })
        };
        let at = |p: &Vector3<f64>| {
            m.joints
                .iter()
                .find(|j| j.kind == JointKind::Ball && (j.point - p).norm() <= 1e-6)
        };
        let lower = on_axis(&g.lca_f).ok_or("no revolute joint through LCA_F")?;
        let upper = on_axis(&g.uca_f).ok_or("no revolute joint through UCA_F")?;
        let upright = at(&g.lca_u).ok_or("no ball joint at LCA_U")?.child;
        let tie_rod = at(&g.tierod_c).map(|j| j.child);
        let rack = m.rack.map(|j| m.joints[j].child);
        let wheel = m.tire.as_ref().ok_or("no tyre")?.link;
        Ok(Roles {
            chassis: lower.parent,
            lower: lower.child,
            upper: upper.child,
            upright,
            wheel,
            tie_rod,
            rack,
        })
    }

    /// Length of a force element's line at a pose (chassis held), m: each end carried by its
    /// link's motion since design.
    pub fn line_length(
        &self,
        g: &Geometry,
        p: &Pose,
        l: &crate::model::mechanism::LineElement,
    ) -> f64 {
        let at = |k: usize, x: &Vector3<f64>| self.motion(k, g, p).map_or(*x, |mo| mo.apply(x));
        (at(l.link1, &l.point1) - at(l.link2, &l.point2)).norm()
    }

    /// The motion of a link at a pose; `None` for the chassis and the ground.
    pub fn motion(&self, link: usize, g: &Geometry, p: &Pose) -> Option<Motion> {
        let about = |a: &Vector3<f64>, b: &Vector3<f64>, th: f64| {
            Motion::about(
                a,
                Rotation3::from_axis_angle(&Unit::new_normalize(a - b), th),
            )
        };
        if link == self.lower {
            Some(about(&g.lca_f, &g.lca_b, p.theta_lower))
        } else if link == self.upper {
            Some(about(&g.uca_f, &g.uca_b, p.theta_upper))
        } else if link == self.upright || link == self.wheel {
            Some(Motion {
                rot: p.rot,
                trans: p.lca_u - p.rot * g.lca_u,
            })
        } else if Some(link) == self.tie_rod {
            let c = g.tierod_c + g.rack_axis.unwrap_or_else(Vector3::zeros) * p.rack;
            let r = Rotation3::rotation_between(&(g.tierod_u - g.tierod_c), &(p.tierod_u - c))
                .unwrap_or_else(Rotation3::identity);
            Some(Motion {
                rot: r,
                trans: c - r * g.tierod_c,
            })
        } else if Some(link) == self.rack {
            Some(Motion {
                rot: Rotation3::identity(),
                trans: g.rack_axis.unwrap_or_else(Vector3::zeros) * p.rack,
            })
        } else {
            None
        }
    }
}
