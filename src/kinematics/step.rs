//! Finite-difference steps: the one place that chooses them. Every numerical derivative of the
//! kinematics, the statics and the reductions takes its step from here, so two reports of one
//! quantity (a motion ratio in the statics and in the equivalent 2-DOF, say) agree exactly.
//!
//! A central difference of a quantity found by a linkage solve (the loop closures to
//! |residual| < 1e-13 m) needs a step well above the solve's noise (≈ 1e-13 / h relative) and
//! well below the curves' scale (truncation h²·f‴/6): 1e-4 – 5e-4 m holds both near 1e-8.
//! A closed-form function of lengths or angles needs only ε^(1/3) ≈ 6e-6 of its unit scale; a
//! forward difference (a Newton Jacobian) √ε ≈ 1.5e-8, taken a little larger for safety.

/// Wheel travel (m), central: motion ratios, the kinetic energy's unsprung mass, the potential's
/// gradient and every curve's slope along the travel.
pub const TRAVEL_M: f64 = 5e-4;

/// Rack travel (m), central: steer per rack travel, and the rack force by virtual work.
pub const RACK_M: f64 = 1e-4;

/// A hardpoint coordinate or a linkage state (m or rad), central, of the closed-form loop
/// closures and curves at a fixed state: the hardpoint sensitivities.
pub const COORDINATE: f64 = 1e-6;

/// A linkage state (m or rad), forward: the Jacobian of the loop closures inside Newton.
pub const NEWTON: f64 = 1e-7;

/// The car's static coordinates (m or rad), central: the gradient of its potential energy.
pub const CAR_GRADIENT: f64 = 1e-6;

/// The car's static coordinates (m or rad), central, of that gradient: its Hessian (the step
/// above the gradient's so the gradient's own error does not dominate).
pub const CAR_HESSIAN: f64 = 1e-5;

/// The central difference (f(x + h) − f(x − h)) / 2h of a fallible function.
pub fn central<E>(mut f: impl FnMut(f64) -> Result<f64, E>, x: f64, h: f64) -> Result<f64, E> {
    Ok((f(x + h)? - f(x - h)?) / (2.0 * h))
}

#[cfg(test)]
mod tests {
    #[test]
    fn central_difference_of_a_cubic_has_its_closed_form_error() {
        // d/dx x³ at 2 is 12; the central difference adds h² exactly.
        let h = super::RACK_M;
        let d = super::central(|x| Ok::<_, ()>(x * x * x), 2.0, h).unwrap();
        assert!((d - (12.0 + h * h)).abs() < 1e-9, "{d}");
    }
}
