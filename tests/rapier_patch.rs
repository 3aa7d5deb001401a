//! The patched rapier (`vendor/rapier3d-f64`, PATCHES.md): a branched multibody's mass matrix,
//! which the patch assembles over each link's non-zero Jacobian columns only and factorises in
//! the tree's fill-free order, against the kinetic energy of its links computed body by body.
//! For any generalized velocity q̇ the links' velocities are Jᵢ q̇ and their energy
//! T = Σ ½ (m vᵢ² + ωᵢᵀ Iᵢ ωᵢ) = ½ q̇ᵀ M q̇, so the momentum ∂T/∂q̇ is M q̇: solving rapier's
//! factorised M against it must give q̇ back, for several q̇ (a dropped column, a wrong
//! ancestor, a transposed product or a wrong elimination step breaks it).

use rapier3d_f64::math::Vector as V;
use rapier3d_f64::prelude::*;

/// A chassis on a free root with four branches, each an arm on a revolute, an upright on a
/// ball and a wheel on a revolute: the car's tree shape, 6 + 4 × 5 = 26 coordinates.
fn branched_tree() -> (PhysicsWorld, MultibodyJointHandle) {
    let mut w = PhysicsWorld::new();
    let body = |w: &mut PhysicsWorld, p: V, m: f64, i: V| {
        w.bodies.insert(
            RigidBodyBuilder::dynamic()
                .translation(p)
                .additional_mass_properties(MassProperties::new(V::new(0.01, -0.02, 0.03), m, i))
                .can_sleep(false)
                .build(),
        )
    };
    let chassis = body(
        &mut w,
        V::new(0.0, 0.0, 0.5),
        1200.0,
        V::new(480.0, 2100.0, 2300.0),
    );
    let mut first = None;
    for (k, (x, y)) in [(1.2, 0.6), (1.2, -0.6), (-1.5, 0.6), (-1.5, -0.6)]
        .into_iter()
        .enumerate()
    {
        let arm = body(&mut w, V::new(x, y, 0.2), 4.0, V::new(0.05, 0.03, 0.07));
        let upright = body(
            &mut w,
            V::new(x, y * 1.2, 0.3),
            8.0,
            V::new(0.12, 0.05, 0.1),
        );
        let wheel = body(&mut w, V::new(x, y * 1.3, 0.3), 20.0, V::new(0.9, 1.6, 0.9));
        let h = w
            .multibody_joints
            .insert(
                chassis,
                arm,
                RevoluteJointBuilder::new(V::new(1.0, 0.1 * k as f64, 0.0).normalize())
                    .local_anchor1(V::new(x, y * 0.6, -0.3))
                    .local_anchor2(V::new(0.0, -y * 0.4, 0.0)),
                true,
            )
            .unwrap();
        first.get_or_insert(h);
        w.multibody_joints.insert(
            arm,
            upright,
            SphericalJointBuilder::new()
                .local_anchor1(V::new(0.0, y * 0.2, 0.0))
                .local_anchor2(V::new(0.0, 0.0, -0.1)),
            true,
        );
        w.multibody_joints.insert(
            upright,
            wheel,
            RevoluteJointBuilder::new(V::Y)
                .local_anchor1(V::new(0.0, y * 0.1, 0.0))
                .local_anchor2(V::ZERO),
            true,
        );
    }
    w.integration_parameters.dt = 1e-3;
    w.step();
    (w, first.unwrap())
}

/// The links' kinetic energy, J, with the tree moving at generalized velocity `qd`.
fn links_energy(w: &mut PhysicsWorld, h: MultibodyJointHandle, qd: &nalgebra::DVector<f64>) -> f64 {
    let (mb, _) = w.multibody_joints.get(h).unwrap();
    let vels: Vec<(RigidBodyHandle, nalgebra::Vector6<f64>)> = mb
        .links()
        .enumerate()
        .map(|(i, link)| (link.rigid_body_handle(), mb.body_jacobian(i) * qd))
        .collect();
    vels.into_iter()
        .map(|(rb, v)| {
            let b = &mut w.bodies[rb];
            b.set_linvel(V::new(v[0], v[1], v[2]), false);
            b.set_angvel(V::new(v[3], v[4], v[5]), false);
            b.kinetic_energy()
        })
        .sum()
}

#[test]
fn a_branched_tree_s_mass_matrix_is_its_links_kinetic_energy() {
    let (mut w, h) = branched_tree();
    let n = {
        let (mb, _) = w.multibody_joints.get_mut(h).unwrap();
        // Reassemble and factorise the mass matrix at the current pose (the patched
        // update_mass_matrix and its tree factorisation).
        mb.dof_inverse_inertia(&w.bodies);
        mb.ndofs()
    };
    assert_eq!(n, 26, "the tree's coordinates");
    let mut worst = 0.0f64;
    for trial in 0..4 {
        // A spread of generalized velocities, every coordinate moving.
        let qd =
            nalgebra::DVector::from_fn(n, |i, _| ((i * 7 + trial * 13) % 11) as f64 / 5.0 - 1.0);
        // The generalized momentum M q̇ = ∂T/∂q̇ from the links' energy alone (a central
        // difference, exact for a quadratic form up to rounding).
        let mut p = nalgebra::DVector::zeros(n);
        for k in 0..n {
            let mut e = qd.clone();
            e[k] += 1.0;
            let up = links_energy(&mut w, h, &e);
            e[k] -= 2.0;
            p[k] = 0.5 * (up - links_energy(&mut w, h, &e));
        }
        let ke_links = links_energy(&mut w, h, &qd);
        // Rapier's mass matrix must map it back to q̇: M⁻¹ (M q̇) = q̇.
        let mut x = p.clone();
        let (mb, _) = w.multibody_joints.get(h).unwrap();
        assert!(mb.inv_augmented_mass().solve_mut(&mut x));
        let rel = (&x - &qd).amax() / qd.amax();
        eprintln!(
            "q̇ {trial}: links {ke_links:.9} J, ½ q̇ᵀ p = {:.9} J; M⁻¹ p − q̇ {rel:.1e} of q̇",
            0.5 * qd.dot(&p)
        );
        assert!(ke_links > 1.0, "every link moves");
        worst = worst.max(rel);
    }
    // Measured 1.3e-13 to 6.1e-13 (rounding); a wrong entry of M, or a wrong step of its
    // factorisation, moves it by its share.
    assert!(worst < 1e-11, "{worst}");
}
