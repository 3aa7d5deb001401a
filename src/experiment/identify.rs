//! A plant's modes about its static position by finite differences of its step map, from the
//! outside: the plant is started at rest, kicked by a short pulse (a (1 − cos) bump of the road
//! of ±ε over ten steps; the actuator pushing ±F for one step), and left free; the central differences of
//! the ± runs, step by step, are its linear response with the even-order terms (and whatever
//! the plant does unkicked) cancelled. The step map Φ of the chosen state signals follows by
//! least squares from x_{n+1} = Φ x_n over both responses, and each eigenvalue μ of Φ is a
//! continuous one, λ = ln μ / dt. Works on any plant (the rapier multibody, whose equations are
//! not written anywhere, included).

use nalgebra::{Complex, DMatrix};

use crate::plant::{Mode, Plant};
use crate::road::{Mode as RoadMode, Road, Shape};

/// The identified modes.
#[derive(Debug, Clone, serde::Serialize)]
pub struct Identified {
    /// Continuous eigenvalues, 1/s, by ascending |Im| then |Re|.
    #[serde(skip)]
    pub eigenvalues: Vec<Complex<f64>>,
    /// The oscillatory ones as modes (frequency, damping), by ascending frequency.
    pub modes: Vec<Mode>,
    /// ‖Y − ΦX‖ / ‖Y‖ of the fit: how far the plant is from a linear map of these states.
    pub residual: f64,
}

/// Identify the modes of `plant` about its static position, stepped at `dt` for `duration`
/// s after the pulses, from the signals `states` (they must determine its state: positions
/// and velocities of every coordinate). `eps` is the road pulse (m); the actuator pulse is
/// `force_per_m`·ε N (when the plant has an actuator).
pub fn identify(
    plant: &mut dyn Plant,
    dt: f64,
    duration: f64,
    eps: f64,
    force_per_m: f64,
    states: &[&str],
) -> Result<Identified, String> {
    let idx: Vec<usize> = states
        .iter()
        .map(|s| {
            plant
                .signals()
                .iter()
                .position(|n| n == s)
                .ok_or_else(|| format!("the {} plant reports no '{s}'", plant.kind()))
        })
        .collect::<Result<_, _>>()?;
    let n_act = plant.actuators().len();
    let steps = (duration / dt).round() as usize;
    // One run: the pulse (a (1 − cos) bump of the road ±ε over BUMP_STEPS steps, or the
    // actuator at ±F for one step) then free; the states after every step from the first
    // free one.
    let mut run = |road_pulse: bool, sign: f64| -> Result<Vec<Vec<f64>>, String> {
        let shape = if road_pulse {
            Shape::Cosine {
                height: sign * eps,
                at: 0.0,
                length: BUMP_STEPS as f64 * dt,
            }
        } else {
            Shape::Flat
        };
        let road = Road {
            mode: RoadMode::Time,
            left: shape.clone(),
            right: shape,
        }
        .bind(plant.wheel_sites());
        plant.reset(&road, dt)?;
        let pulse = if road_pulse { BUMP_STEPS } else { 1 };
        let read = |p: &dyn Plant| idx.iter().map(|&i| p.signal(i)).collect::<Vec<f64>>();
        let mut out = Vec::with_capacity(steps + 1);
        for k in 0..pulse + steps {
            let f = if !road_pulse && k == 0 {
                sign * force_per_m * eps
            } else {
                0.0
            };
            plant.step(k as f64 * dt, dt, &road, &vec![f; n_act]);
            if let Some(e) = plant.close_step(dt) {
                return Err(e);
            }
            if k + 1 >= pulse {
                out.push(read(plant));
            }
        }
        Ok(out)
    };
    let mut pulses = vec![true];
    if n_act > 0 {
        pulses.push(false);
    }
    let n = states.len();
    let mut x_cols: Vec<Vec<f64>> = Vec::new();
    let mut y_cols: Vec<Vec<f64>> = Vec::new();
    for p in pulses {
        let (a, b) = (run(p, 1.0)?, run(p, -1.0)?);
        let d: Vec<Vec<f64>> = a
            .iter()
            .zip(&b)
            .map(|(x, y)| {
                x.iter()
                    .zip(y)
                    .map(|(u, v)| (u - v) / (2.0 * eps))
                    .collect()
            })
            .collect();
        for w in d.windows(2) {
            x_cols.push(w[0].clone());
            y_cols.push(w[1].clone());
        }
    }
    // Scale each state to unit RMS so that positions and velocities weigh alike.
    let m = x_cols.len();
    let scale: Vec<f64> = (0..n)
        .map(|i| {
            let s = (x_cols.iter().map(|c| c[i] * c[i]).sum::<f64>() / m as f64).sqrt();
            if s > 0.0 {
                s
            } else {
                1.0
            }
        })
        .collect();
    let x = DMatrix::from_fn(n, m, |i, j| x_cols[j][i] / scale[i]);
    let y = DMatrix::from_fn(n, m, |i, j| y_cols[j][i] / scale[i]);
    let xxt = &x * x.transpose();
    let inv = xxt
        .try_inverse()
        .ok_or("the responses do not span the states: the pulses leave a mode unexcited")?;
    let phi = &y * x.transpose() * inv;
    let residual = (&y - &phi * &x).norm() / y.norm();
    let mu = phi
        .clone()
        .try_schur(f64::EPSILON, 100_000)
        .ok_or("the step map's eigenvalues did not converge")?
        .complex_eigenvalues();
    let mut eigenvalues: Vec<Complex<f64>> = mu.iter().map(|m| m.ln() / dt).collect();
    eigenvalues.sort_by(|a, b| {
        a.im.abs()
            .total_cmp(&b.im.abs())
            .then(a.re.abs().total_cmp(&b.re.abs()))
    });
    let mut modes: Vec<Mode> = eigenvalues
        .iter()
        .filter(|l| l.im > 1e-9)
        .map(|l| {
            let wn = l.norm();
            Mode {
                freq_hz: wn / (2.0 * std::f64::consts::PI),
                damped_freq_hz: l.im / (2.0 * std::f64::consts::PI),
                damping_ratio: -l.re / wn,
                dof: String::new(),
            }
        })
        .collect();
    modes.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
    Ok(Identified {
        eigenvalues,
        modes,
        residual,
    })
}

/// Steps of the road's pulse.
const BUMP_STEPS: usize = 10;

/// The state signals of a corner (one body over one wheel).
pub const CORNER_STATES: [&str; 4] = ["body_z_m", "wheel_z_m", "body_vz_mps", "wheel_vz_mps"];
