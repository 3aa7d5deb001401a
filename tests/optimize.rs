//! The GA against an independently computed optimum: the damping of a 2-DOF quarter car that
//! minimises body-acceleration variance under a white-noise road velocity, from the
//! Lyapunov equation of its free-body equations on a fine grid.

use nalgebra::{DMatrix, DVector};
use wishbone::ga;

/// Stationary variance of body acceleration for road velocity white noise of unit intensity.
/// State [z_b − z_r, ż_b, z_w − z_r, ż_w]; A P + P Aᵀ + G Gᵀ = 0 solved by Kronecker products.
fn body_acc_variance(c: f64) -> f64 {
    let (mb, mw, k, kt) = (241.5, 41.5, 6000.0, 14000.0);
    let a = DMatrix::from_row_slice(
        4,
        4,
        &[
            0.0,
            1.0,
            0.0,
            0.0,
            -k / mb,
            -c / mb,
            k / mb,
            c / mb,
            0.0,
            0.0,
            0.0,
            1.0,
            k / mw,
            c / mw,
            -(k + kt) / mw,
            -c / mw,
        ],
    );
    let g = DVector::from_row_slice(&[-1.0, 0.0, -1.0, 0.0]);
    let i = DMatrix::<f64>::identity(4, 4);
    let kron = |x: &DMatrix<f64>, y: &DMatrix<f64>| x.kronecker(y);
    let l = kron(&i, &a) + kron(&a, &i);
    let q = &g * g.transpose();
    let vq = DVector::from_column_slice(q.as_slice());
    let p = l.lu().solve(&(-vq)).unwrap();
    let p = DMatrix::from_column_slice(4, 4, p.as_slice());
    let cm = DVector::from_row_slice(&[-k / mb, -c / mb, k / mb, c / mb]);
    (cm.transpose() * p * cm)[(0, 0)]
}

#[test]
fn ga_finds_the_damping_that_minimises_body_acceleration_variance() {
    // Grid of 1 N·s/m steps, then 0.01 N·s/m steps around its best: the optimum to 1e-5.
    let grid = |from: f64, to: f64, step: f64| {
        let (mut c_best, mut v_best) = (from, f64::INFINITY);
        let n = ((to - from) / step).round() as usize;
        for i in 0..=n {
            let c = from + i as f64 * step;
            let v = body_acc_variance(c);
            if v < v_best {
                (c_best, v_best) = (c, v);
            }
        }
        (c_best, v_best)
    };
    let (coarse, _) = grid(50.0, 5000.0, 1.0);
    let (c_best, v_best) = grid(coarse - 2.0, coarse + 2.0, 0.01);
    let p = ga::Params {
        population: 30,
        generations: 40,
        seed: 11,
        ..ga::Params::default()
    };
    let out = ga::minimize(
        |x| body_acc_variance(x[0]),
        &[(50.0, 5000.0)],
        &p,
        |_, _| {},
    );
    eprintln!(
        "grid optimum {c_best} N·s/m (variance {v_best:.4}), GA {:.1} N·s/m (variance {:.4})",
        out.best[0], out.cost
    );
    assert!(c_best > 60.0 && c_best < 4990.0, "an interior optimum");
    // The manual claims 0.1 %.
    assert!(
        (out.best[0] / c_best - 1.0).abs() < 1e-3,
        "GA {} vs grid {c_best}",
        out.best[0]
    );
}
