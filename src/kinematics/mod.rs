//! Kinematics: the linkage solved by Newton on its loop equations (travel, rack), the static
//! position of a corner by virtual work, the car's static position and assembly, and the
//! kinematic curves' sensitivities to the hardpoints.
//! Depends on `model` only.

pub mod car;
pub mod compliance;
pub mod curves;
pub mod linkage;
pub mod sensitivity;
pub mod statics;
pub mod steering;
pub mod step;

/// `n` evenly spaced values from `lo` to `hi`, both included (`n` ≥ 2): a sweep's travels.
pub fn grid(lo: f64, hi: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|i| lo + (hi - lo) * i as f64 / (n - 1) as f64)
        .collect()
}
