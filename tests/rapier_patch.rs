//! The patched rapier (`vendor/rapier3d-f64`, PATCHES.md): a branched multibody's mass matrix,
//! which the patch assembles over each link's non-zero Jacobian columns only, against the
//! kinetic energy of its links computed body by body. For any generalized velocity q̇ the
//! links' velocities are Jᵢ q̇, and ½ q̇ᵀ M q̇ must be Σ ½ (m vᵢ² + ωᵢᵀ Iᵢ ωᵢ): a quadratic form
//! equal for several q̇ holds every entry of M (a dropped column, a wrong ancestor or a
//! transposed product breaks it).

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

#[test]
fn a_branched_tree_s_mass_matrix_is_its_links_kinetic_energy() {
    let (mut w, h) = branched_tree();
    let (mb, _) = w.multibody_joints.get_mut(h).unwrap();
    let n = mb.ndofs();
    assert_eq!(n, 26, "the tree's coordinates");
    // Reassemble the mass matrix at the current pose (the patched update_mass_matrix).
    mb.dof_inverse_inertia(&w.bodies);
    let (p, l, u) = mb.inv_augmented_mass().clone().unpack();
    let mut m = l * u;
    p.inv_permute_rows(&mut m);
    let mut worst = 0.0f64;
    for trial in 0..4 {
        // A spread of generalized velocities, every coordinate moving.
        let qd =
            nalgebra::DVector::from_fn(n, |i, _| ((i * 7 + trial * 13) % 11) as f64 / 5.0 - 1.0);
        let ke_gen = 0.5 * qd.dot(&(&m * &qd));
        let mut ke_links = 0.0;
        for (i, link) in mb.links().enumerate() {
            let v = mb.body_jacobian(i) * &qd;
            let b = &mut w.bodies[link.rigid_body_handle()];
            b.set_linvel(V::new(v[0], v[1], v[2]), false);
            b.set_angvel(V::new(v[3], v[4], v[5]), false);
            ke_links += b.kinetic_energy();
        }
        let rel = (ke_gen / ke_links - 1.0).abs();
        eprintln!("q̇ {trial}: ½ q̇ᵀ M q̇ = {ke_gen:.9} J, links {ke_links:.9} J, {rel:.1e} apart");
        assert!(ke_links > 1.0, "every link moves");
        worst = worst.max(rel);
    }
    // Measured 2e-16 (rounding); a wrong entry moves it by its share of the energy.
    assert!(worst < 1e-12, "{worst}");
}
