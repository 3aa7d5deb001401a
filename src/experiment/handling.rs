//! The car that handles against its single-track model: the bicycle derived from the car
//! (mass, yaw inertia, axle positions from the URDF and the statics; each axle's cornering
//! stiffness and relaxation length from its tyre at the static load; roll steer and roll
//! camber from the corners' kinematics, for the model with roll), run on the car's own
//! steering and speed (a path-following car's replayed), the NRMSE of yaw rate, lateral
//! acceleration and sideslip; and for steady-state circular driving, the understeer budget:
//! the car's understeer gradient against the bicycle's m/L·(b/C_f − a/C_r) and the difference
//! split into its causes.

use super::simulate::{self, CaseResult};
use crate::error::{Error, Result};
use crate::metrics::nrmse;
use crate::model::params::{Bicycle, BicycleRoll};
use crate::model::tire::TireModel;
use crate::plant::tire::magic_formula::{evaluate, MfInput};
use crate::reduce::bicycle::BicycleGeometry;
use crate::scene::{Case, ModelSpec};

/// The signals the comparison reports, the car's and the bicycle's names alike.
pub const SIGNALS: [&str; 3] = ["yaw_rate_radps", "lat_accel_mps2", "sideslip_rad"];

/// The standard gravity the understeer gradients are read per, m/s².
const G: f64 = 9.80665;

/// A tyre's cornering stiffness (N/rad, positive), camber stiffness dFy/dγ (N/rad, ISO) and
/// relaxation length σα (m) at load `fz` (the linear tyre has no camber stiffness).
fn tire_at(model: &TireModel, fz: f64, linearised: bool) -> (f64, f64, f64) {
    let (c, sigma) = crate::plant::tire::cornering_stiffness(model, fz);
    let camber = match model {
        TireModel::MagicFormula(p) if !linearised => {
            let fy = |gamma: f64| {
                evaluate(
                    p,
                    &MfInput {
                        fz,
                        kappa: 0.0,
                        alpha: 0.0,
                        gamma,
                        vcx: 20.0,
                        vc: 20.0,
                    },
                )
                .fy
            };
            let h = 1e-4;
            (fy(h) - fy(-h)) / (2.0 * h)
        }
        _ => 0.0,
    };
    (c, camber, sigma)
}

/// The bicycle model of a case's car (with `roll`, the model with roll), and what the car
/// gave it.
pub fn bicycle_of(case: &Case, roll: bool) -> Result<(Bicycle, BicycleGeometry)> {
    let ModelSpec::Car(c) = &case.model else {
        return Err(Error::usage(format!(
            "case '{}': the bicycle model is derived from a car",
            case.name
        )));
    };
    let tire = c.tire.as_ref().ok_or_else(|| {
        Error::usage(format!(
            "case '{}': the car's tyres push only along the road's normal: no cornering stiffness for a bicycle model ([tire] in its car file)",
            case.name
        ))
    })?;
    let ratio = c.spec.steering.as_ref().map_or(1.0, |s| s.ratio);
    let geo = crate::reduce::bicycle::derive(&c.spec, &c.front, &c.rear, c.gravity_mps2)
        .map_err(|e| Error::usage(format!("{}: {e}", c.car_path.display())))?;
    let (cf, gf, sf) = tire_at(tire, geo.front_wheel_load_n, c.linear_tires);
    let (cr, gr, sr) = tire_at(tire, geo.rear_wheel_load_n, c.linear_tires);
    // A car whose tyres read the chassis's heading sees no roll steer or roll camber.
    let kin = if c.rigid_kinematics { 0.0 } else { 1.0 };
    let b = Bicycle {
        mass_kg: geo.mass_kg,
        yaw_inertia_kgm2: geo.yaw_inertia_kgm2,
        front_axle_m: geo.front_axle_m,
        rear_axle_m: geo.rear_axle_m,
        front_cornering_n_per_rad: 2.0 * cf,
        rear_cornering_n_per_rad: 2.0 * cr,
        front_relaxation_m: sf,
        rear_relaxation_m: sr,
        steering_ratio: ratio,
        roll: roll.then_some(BicycleRoll {
            sprung_mass_kg: geo.sprung_mass_kg,
            roll_arm_m: geo.roll_arm_m,
            roll_inertia_kgm2: geo.roll_inertia_kgm2,
            roll_stiffness_nm_per_rad: geo.roll_stiffness_nm_per_rad,
            roll_damping_nms_per_rad: geo.roll_damping_nms_per_rad,
            front_roll_steer: kin * geo.front_roll_steer,
            rear_roll_steer: kin * geo.rear_roll_steer,
            front_roll_camber_n_per_rad: kin * 2.0 * gf * geo.front_roll_inclination,
            rear_roll_camber_n_per_rad: kin * 2.0 * gr * geo.rear_roll_inclination,
        }),
    };
    Ok((b, geo))
}

/// One signal of the car against a bicycle model.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Gap {
    pub signal: String,
    /// RMS of the difference over the car's peak-to-peak.
    pub nrmse: f64,
}

/// A case of a car that handles against its bicycle models.
#[derive(Debug, Clone)]
pub struct HandlingComparison {
    pub bicycle: Bicycle,
    pub geometry: BicycleGeometry,
    pub car: CaseResult,
    /// The bicycle (sideslip and yaw) and the bicycle with roll, on the car's steering and
    /// speed.
    pub plain: CaseResult,
    pub with_roll: CaseResult,
    /// Each of [`SIGNALS`] (and roll for the model with roll).
    pub gaps_plain: Vec<Gap>,
    pub gaps_roll: Vec<Gap>,
    /// The understeer budget, when the case drove steady-state circles.
    pub budget: Option<UndersteerBudget>,
}

/// Run a car case and its two bicycle models on its own steering and speed.
pub fn compare(case: &Case) -> Result<HandlingComparison> {
    let car = simulate::run_case(case)?;
    let (plain_p, geometry) = bicycle_of(case, false)?;
    let (roll_p, _) = bicycle_of(case, true)?;
    let rec = &car.record;
    let col = |s: &str| rec.get(s).map(|c| c.to_vec()).unwrap_or_default();
    // The car's steering and speed as it drove them.
    let table =
        |y: Vec<f64>| crate::road::Shape::Table(crate::road::Table::new(rec.time.clone(), y));
    let steer: Vec<f64> = col("steer_wheel_deg")
        .iter()
        .map(|d| d.to_radians())
        .collect();
    let mut bc = case.clone();
    bc.steer_wheel = Some(crate::plant::car::Steering::Wheel(table(steer)));
    bc.speed = Some((table(col("speed_mps")), false));
    let run = |p: Bicycle| -> Result<CaseResult> {
        let mut c = bc.clone();
        c.model = ModelSpec::Bicycle(Box::new(p));
        let mut r = simulate::run_case(&c)?;
        r.record.model = "bicycle".into();
        Ok(r)
    };
    let plain = run(plain_p.clone())?;
    let mut with_roll = run(roll_p)?;
    with_roll.record.model = "bicycle_roll".into();
    let gaps = |b: &CaseResult, roll: bool| -> Vec<Gap> {
        SIGNALS
            .iter()
            .chain(roll.then_some(&"roll_rad"))
            .map(|s| Gap {
                signal: s.to_string(),
                nrmse: nrmse(&col(s), b.record.get(s).unwrap_or(&[])),
            })
            .collect()
    };
    let budget = understeer_budget(&car, &plain_p, &geometry, case);
    Ok(HandlingComparison {
        gaps_plain: gaps(&plain, false),
        gaps_roll: gaps(&with_roll, true),
        bicycle: plain_p,
        geometry,
        car,
        plain,
        with_roll,
        budget,
    })
}

/// The car's understeer gradient against the bicycle's, the difference split into causes;
/// all in deg/g. Each cause is the textbook's term for one effect alone, evaluated with the
/// car's own roll gradient and load transfer (its steady-state record) and its kinematics and
/// tyres; what they leave is `residual`.
#[derive(Debug, Clone, serde::Serialize)]
pub struct UndersteerBudget {
    /// The car's, from its steady-state record (`understeer_gradient_deg_per_g`).
    pub car: f64,
    /// The bicycle's m/L·(b/C_f − a/C_r): the tyres' cornering stiffnesses at the static loads.
    pub bicycle: f64,
    /// Roll steer: −(ε_f − ε_r)·dφ/da_y (both wheels of an axle steered by the body's roll;
    /// ε from the kinematics, dφ/da_y the car's roll gradient).
    pub roll_steer: f64,
    /// Camber thrust of the roll: dφ/da_y·(Γ_r/C_r − Γ_f/C_f), Γ an axle's lateral force per
    /// roll through its wheels' inclination (the tyres' camber stiffness).
    pub camber_thrust: f64,
    /// Lateral load transfer through the tyres' load sensitivity and nonlinearity over the
    /// fit's range (0.05 to 0.4 g), and their offsets at zero slip (conicity, ply steer): the
    /// slip each axle's pair of tyres needs at the loads the car's wheels carried, against
    /// the bicycle's.
    pub load_transfer: f64,
    /// Static toe with load transfer: an axle's toed wheels weighted by their cornering
    /// stiffness at the transferred loads steer the axle by τ·(C′/C)·dΔF/da_y.
    pub static_toe: f64,
    /// Static camber with load transfer: the camber thrust of the static camber, unequal
    /// between the loaded and the unloaded wheel.
    pub static_camber: f64,
    /// The tyres' aligning moments: each axle's pneumatic trail t (−ΔM_z/ΔF_y at its static
    /// load) turns the yaw balance to F_f(a − t_f) = F_r(b + t_r), more force on the front.
    pub aligning_moment: f64,
    /// The front and rear pneumatic trails used, m.
    pub pneumatic_trail_m: [f64; 2],
    /// Compliance steer (bushings): each axle's wheels steered by their lateral forces and
    /// aligning moments through the bushings, δ_c = s_y·F_y + s_z·M_z (s_y, s_z the K&C
    /// rig's lateral-force and aligning-moment steer at the static load, the mean of the
    /// axle's two wheels; F_y each wheel's share of the axle's steady force, M_z = −t·F_y),
    /// so that the axles need δ_c,r − δ_c,f more steer per a_y. Zero for a car without
    /// bushings (or with `tire_kinematics = "rigid"`).
    pub compliance_steer: f64,
    /// Compliance camber: the lateral force's camber through the bushings (the K&C rig's
    /// lateral-force camber, ISO inclination) and the camber thrust it costs each axle.
    pub compliance_camber: f64,
    /// The K&C compliances used, front then rear axle (each the mean of its two wheels):
    /// steer per lateral force (deg/kN, ISO: a left steer per a leftward force), steer per
    /// aligning moment (deg/kN·m) and ISO inclination per lateral force (deg/kN).
    pub compliance_kc: Option<[[f64; 3]; 2]>,
    /// What the causes leave unexplained: car − (bicycle + the causes).
    pub residual: f64,
    /// The roll gradient used, deg/g (the car's, from its record).
    pub roll_gradient_deg_per_g: f64,
}

/// A tyre's pneumatic trail at load `fz` (m): −ΔM_z/ΔF_y between zero slip and 0.5° of slip
/// (the linear tyre has none).
fn trail(tire: &TireModel, fz: f64, left: bool, linearised: bool) -> f64 {
    use crate::plant::tire::magic_formula::evaluate_mounted;
    match tire {
        TireModel::MagicFormula(p) if !linearised => {
            let at = |alpha: f64| {
                evaluate_mounted(
                    p,
                    left,
                    &MfInput {
                        fz,
                        kappa: 0.0,
                        alpha,
                        gamma: 0.0,
                        vcx: 20.0,
                        vc: 20.0,
                    },
                )
            };
            let (o0, o1) = (at(0.0), at(0.5f64.to_radians()));
            -(o1.mz - o0.mz) / (o1.fy - o0.fy)
        }
        _ => 0.0,
    }
}

/// The least-squares slope of y against x.
fn slope(pts: &[(f64, f64)]) -> Option<f64> {
    if pts.len() < 50 {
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

/// The car's steady samples the understeer gradient is fitted over (their indices).
fn steady_samples(rec: &crate::record::Record) -> Option<Vec<usize>> {
    let ay = rec.get("lat_accel_mps2")?;
    Some(
        (0..ay.len())
            .filter(|&i| (0.05..=0.4).contains(&(ay[i] / G).abs()))
            .collect(),
    )
}

fn understeer_budget(
    car: &CaseResult,
    b: &Bicycle,
    geo: &BicycleGeometry,
    case: &Case,
) -> Option<UndersteerBudget> {
    let rec = &car.record;
    let k_car = crate::metrics::handling::evaluate("understeer_gradient_deg_per_g", rec)?;
    let ModelSpec::Car(c) = &case.model else {
        return None;
    };
    let tire = c.tire.as_ref()?;
    let deg_g = |rad_per_mps2: f64| rad_per_mps2.to_degrees() * G;
    let k_b = deg_g(b.understeer_gradient());
    // The roll gradient the car showed (rad per m/s²).
    let gphi = crate::metrics::handling::evaluate("roll_gradient_deg_per_g", rec)?.to_radians() / G;
    let kin = if c.rigid_kinematics { 0.0 } else { 1.0 };
    let roll_steer = deg_g(-kin * (geo.front_roll_steer - geo.rear_roll_steer) * gphi);
    let (_, gf, _) = tire_at(tire, geo.front_wheel_load_n, c.linear_tires);
    let (_, gr, _) = tire_at(tire, geo.rear_wheel_load_n, c.linear_tires);
    let (gam_f, gam_r) = (
        kin * 2.0 * gf * geo.front_roll_inclination,
        kin * 2.0 * gr * geo.rear_roll_inclination,
    );
    let camber_thrust =
        deg_g(gphi * (gam_r / b.rear_cornering_n_per_rad - gam_f / b.front_cornering_n_per_rad));
    // Each axle's load transfer per a_y: half the difference right − left, N per m/s².
    let idx = steady_samples(rec)?;
    let ay = rec.get("lat_accel_mps2")?;
    let transfer = |l: &str, r: &str| -> Option<f64> {
        let (fl, fr) = (rec.get(l)?, rec.get(r)?);
        slope(
            &idx.iter()
                .map(|&i| (ay[i], 0.5 * (fr[i] - fl[i])))
                .collect::<Vec<_>>(),
        )
    };
    let dft = transfer("fl_tire_force_n", "fr_tire_force_n")?;
    let drt = transfer("rl_tire_force_n", "rr_tire_force_n")?;
    // An axle's toed wheels: weighted by C(F_z ± ΔF), they steer the axle by τ·C′/C·ΔF.
    let sens = |fz: f64, f: &dyn Fn(f64) -> f64| {
        let h = 1e-3 * fz;
        (f(fz + h) - f(fz - h)) / (2.0 * h)
    };
    let cf = |fz: f64| tire_at(tire, fz, c.linear_tires).0;
    let camb = |fz: f64| tire_at(tire, fz, c.linear_tires).1;
    let (f0, r0) = (geo.front_wheel_load_n, geo.rear_wheel_load_n);
    // C′/C: a linear (or linearised) tyre's stiffness goes with its load.
    let rel = |fz: f64| {
        if c.linear_tires || matches!(tire, TireModel::Linear(_)) {
            1.0 / fz
        } else {
            sens(fz, &cf) / cf(fz)
        }
    };
    let toe_steer = |tau: f64, fz: f64, dft: f64| tau * rel(fz) * dft;
    let static_toe = deg_g(
        kin * (toe_steer(geo.rear_static_toe_rad, r0, drt)
            - toe_steer(geo.front_static_toe_rad, f0, dft)),
    );
    // The static camber's thrust, left wheel at ISO inclination −c, the right at +c: the pair
    // pushes 2·c·C_γ′·ΔF (per m/s²).
    let lam = |c0: f64, fz: f64, dft: f64| 2.0 * c0 * sens(fz, &camb) * dft;
    let static_camber = deg_g(
        kin * (lam(geo.rear_static_camber_rad, r0, drt) / b.rear_cornering_n_per_rad
            - lam(geo.front_static_camber_rad, f0, dft) / b.front_cornering_n_per_rad),
    );
    let load_transfer = nonlinear_share(car, b, geo, tire, c.linear_tires).unwrap_or(0.0);
    // The pneumatic trails and the yaw balance they turn.
    let (tf, tr) = (
        trail(tire, f0, true, c.linear_tires),
        trail(tire, r0, true, c.linear_tires),
    );
    let (m, a, bb, l) = (b.mass_kg, b.front_axle_m, b.rear_axle_m, b.wheelbase_m());
    let lp = l + tr - tf;
    let k_mz =
        m / lp * ((bb + tr) / b.front_cornering_n_per_rad - (a - tf) / b.rear_cornering_n_per_rad);
    let aligning_moment = deg_g(k_mz - b.understeer_gradient());
    // Compliance steer and camber through the bushings: each wheel of an axle carries half
    // the axle's steady force, F = m·a_y·(b or a)/L / 2, and the aligning moment −t·F.
    let kc = if kin > 0.0 {
        axle_compliance(c).unwrap_or(None)
    } else {
        None
    };
    let (compliance_steer, compliance_camber) = match kc {
        Some([kf, kr]) => {
            let (ff, fr) = (0.5 * m * bb / l, 0.5 * m * a / l);
            // rad per m/s² of each axle's steer, and its wheels' ISO inclination.
            let per = |k: [f64; 3], f: f64, t: f64| {
                let steer = (k[0] * f - k[1] * t * f) * 1e-3;
                (steer.to_radians(), (k[2] * f * 1e-3).to_radians())
            };
            let (sf, cf_) = per(kf, ff, tf);
            let (sr, cr_) = per(kr, fr, tr);
            // An axle's camber thrust per m/s², N (its two wheels).
            let (thr_f, thr_r) = (2.0 * gf * cf_, 2.0 * gr * cr_);
            (
                deg_g(sr - sf),
                deg_g(thr_r / b.rear_cornering_n_per_rad - thr_f / b.front_cornering_n_per_rad),
            )
        }
        None => (0.0, 0.0),
    };
    let explained = k_b
        + aligning_moment
        + roll_steer
        + camber_thrust
        + load_transfer
        + static_toe
        + static_camber
        + compliance_steer
        + compliance_camber;
    Some(UndersteerBudget {
        car: k_car,
        bicycle: k_b,
        roll_steer,
        camber_thrust,
        load_transfer,
        static_toe,
        static_camber,
        aligning_moment,
        pneumatic_trail_m: [tf, tr],
        compliance_steer,
        compliance_camber,
        compliance_kc: kc,
        residual: k_car - explained,
        roll_gradient_deg_per_g: deg_g(gphi),
    })
}

/// Each axle's K&C compliances at the static load (front, rear; each the mean of the axle's
/// two wheels): steer per lateral force (deg/kN), steer per aligning moment (deg/kN·m), ISO
/// inclination per lateral force (deg/kN, the wheel's top to the right +). `None` for a car
/// without bushings. The car's mechanism on the K&C rig, chassis and racks held
/// ([`super::kc`]).
fn axle_compliance(c: &crate::scene::CarModel) -> Result<Option<[[f64; 3]; 2]>> {
    if c.front.bushings.is_empty() && c.rear.bushings.is_empty() {
        return Ok(None);
    }
    let m = crate::kinematics::car::assemble(&c.spec, &c.front, &c.rear)
        .map_err(|e| Error::usage(format!("{}: {e}", c.car_path.display())))?;
    let set = super::kc::Settings {
        points: 3,
        compliance_points: 0,
        ..Default::default()
    };
    let r = super::kc::run(&m, c.gravity_mps2, &set)
        .map_err(|e| Error::usage(format!("{}: the K&C rig: {e}", c.car_path.display())))?;
    let axle = |l: &str, rr: &str| -> Option<[f64; 3]> {
        let w = |n: &str| r.wheels.iter().find(|w| w.name == n);
        let (a, b) = (w(l)?, w(rr)?);
        let (ga, gb) = (&a.compliance, &b.compliance);
        // ISO inclination: a left wheel's camber (top out +) is its lean to the left.
        Some([
            0.5 * (ga.lateral_steer_deg_per_kn + gb.lateral_steer_deg_per_kn),
            0.5 * (ga.aligning_steer_deg_per_knm + gb.aligning_steer_deg_per_knm),
            0.5 * (-ga.lateral_camber_deg_per_kn + gb.lateral_camber_deg_per_kn),
        ])
    };
    Ok(axle("fl", "fr").zip(axle("rl", "rr")).map(|(f, r)| [f, r]))
}

/// The slope (deg/g) of α̃_f − α̃_r (α̃ = −α, the slip that pushes left) over what the
/// bicycle's linear axles give for the same forces, each axle's pair of tyres taken at the
/// loads the car's wheels carried (the right tyre the mirror of the left; pure side slip at
/// zero inclination: camber and toe are their own terms).
fn nonlinear_share(
    car: &CaseResult,
    b: &Bicycle,
    geo: &BicycleGeometry,
    tire: &TireModel,
    linear: bool,
) -> Option<f64> {
    use crate::plant::tire::magic_formula::evaluate_mounted;
    let rec = &car.record;
    let ay = rec.get("lat_accel_mps2")?;
    let loads: Vec<&[f64]> = ["fl", "fr", "rl", "rr"]
        .iter()
        .map(|c| rec.get(&format!("{c}_tire_force_n")))
        .collect::<Option<_>>()?;
    let l = b.wheelbase_m();
    let (m, a, bb) = (b.mass_kg, b.front_axle_m, b.rear_axle_m);
    let (f0, r0) = (geo.front_wheel_load_n, geo.rear_wheel_load_n);
    // The slip angle α̃ at which the pair (left at f1, right at f2) pushes `f` N to the left.
    let slip = |f1: f64, f2: f64, f0: f64, f: f64| -> f64 {
        let fy = |al: f64| match tire {
            TireModel::MagicFormula(p) if !linear => {
                let one = |fz: f64, left: bool| {
                    evaluate_mounted(
                        p,
                        left,
                        &MfInput {
                            fz,
                            kappa: 0.0,
                            alpha: -al,
                            gamma: 0.0,
                            vcx: 20.0,
                            vc: 20.0,
                        },
                    )
                    .fy
                };
                one(f1, true) + one(f2, false)
            }
            // A linear tyre (or one linearised at the axle's static load `f0`): its force
            // goes with the load.
            _ => {
                let c = if linear {
                    crate::plant::tire::cornering_stiffness(tire, f0).0 * (f1 + f2) / f0
                } else {
                    crate::plant::tire::cornering_stiffness(tire, f1).0
                        + crate::plant::tire::cornering_stiffness(tire, f2).0
                };
                c * al
            }
        };
        let (mut lo, mut hi) = (-0.3, 0.3);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if fy(mid) < f {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let pts: Vec<(f64, f64)> = steady_samples(rec)?
        .into_iter()
        .map(|i| {
            // The axles' steady forces for this a_y (the bicycle's moment balance).
            let (ff, fr) = (m * ay[i] * bb / l, m * ay[i] * a / l);
            let nl =
                slip(loads[0][i], loads[1][i], f0, ff) - slip(loads[2][i], loads[3][i], r0, fr);
            let lin = ff / b.front_cornering_n_per_rad - fr / b.rear_cornering_n_per_rad;
            (ay[i] / G, (nl - lin).to_degrees())
        })
        .collect();
    slope(&pts)
}
