//! Closed-form checks of the lumped models, the road generator and the metrics.

mod common;
use common::*;

use wishbone::model::params::{HalfCar, QuarterCar};
use wishbone::plant::{quarter_car, Integrator};
use wishbone::road::{self, Iso8608};

#[test]
fn quarter_car_undamped_frequencies() {
    let mut p = QuarterCar::seed001();
    p.damper_ns_per_m = 0.0;
    p.tire_damping_ns_per_m = 0.0;
    let plant = quarter_car::build(&p, Integrator::Rk4).unwrap();
    let modes = plant.modes();
    let (mb, mw, k, kt) = (
        p.sprung_mass_kg,
        p.unsprung_mass_kg,
        p.spring_n_per_m,
        p.tire_n_per_m,
    );
    // det(K − ω² M) = 0 for the two-mass chain.
    let s = k / mb + (k + kt) / mw;
    let disc = (s * s - 4.0 * k * kt / (mb * mw)).sqrt();
    let w = [(0.5 * (s - disc)).sqrt(), (0.5 * (s + disc)).sqrt()];
    assert_eq!(modes.len(), 2);
    for (m, wi) in modes.iter().zip(w) {
        let f = wi / (2.0 * std::f64::consts::PI);
        assert!((m.freq_hz / f - 1.0).abs() < 1e-9, "{} vs {f}", m.freq_hz);
        assert!(m.damping_ratio.abs() < 1e-9);
    }
    assert_eq!(modes[0].dof, "body_z");
    assert_eq!(modes[1].dof, "wheel_z");
}

#[test]
fn quarter_car_damped_modes_are_roots_of_the_characteristic_polynomial() {
    // det(M s² + C s + K) for the quarter car, expanded by hand, as a quartic in s.
    let p = QuarterCar::passenger();
    let (mb, mw, k, c, kt, ct) = (
        p.sprung_mass_kg,
        p.unsprung_mass_kg,
        p.spring_n_per_m,
        p.damper_ns_per_m,
        p.tire_n_per_m,
        p.tire_damping_ns_per_m,
    );
    let poly = |s: nalgebra::Complex<f64>| {
        (mb * s * s + c * s + k) * (mw * s * s + (c + ct) * s + k + kt) - (c * s + k) * (c * s + k)
    };
    let plant = quarter_car::build(&p, Integrator::Rk4).unwrap();
    let modes = plant.modes();
    assert_eq!(modes.len(), 2);
    for m in &modes {
        let wn = 2.0 * std::f64::consts::PI * m.freq_hz;
        let s = nalgebra::Complex::new(
            -m.damping_ratio * wn,
            wn * (1.0 - m.damping_ratio.powi(2)).sqrt(),
        );
        let scale = mb * mw * wn.powi(4);
        assert!(
            poly(s).norm() / scale < 1e-9,
            "residual {}",
            poly(s).norm() / scale
        );
    }
}

#[test]
fn half_car_static_deflection() {
    // Seed 003 has k_f L_f = k_r L_r, so the body sinks without pitching by M g/(2k_f + 2k_r).
    let p = HalfCar::seed003();
    let plant =
        wishbone::plant::half_car::build(&p, false, road::Shape::Flat, Integrator::Rk4).unwrap();
    let st = plant.static_report();
    let z = st.iter().find(|s| s.0 == "body_z_m").unwrap().1;
    let th = st.iter().find(|s| s.0 == "pitch_rad").unwrap().1;
    let expect = -p.body_mass_kg * p.gravity_mps2
        / (2.0 * p.front_spring_n_per_m + 2.0 * p.rear_spring_n_per_m);
    assert!((z - expect).abs() < 1e-12, "{z} vs {expect}");
    assert!(th.abs() < 1e-12);
    // Forces: the axles share the weight by the lever rule.
    let ff = st.iter().find(|s| s.0 == "front_force_n").unwrap().1;
    let l = p.front_axle_m + p.rear_axle_m;
    assert!((ff - p.body_mass_kg * p.gravity_mps2 * p.rear_axle_m / l).abs() < 1e-9);
}

fn energy_drift(integrator: &str) -> f64 {
    use wishbone::scene::Scene;
    let sets = vec![
        "model.damper_ns_per_m=0".to_string(),
        "model.tire_damping_ns_per_m=0".to_string(),
        format!("sim.integrator=\"{integrator}\""),
    ];
    let sc = Scene::load(&root().join("scenes/seed001_quarter_step.toml"), &sets).unwrap();
    let case = &sc.cases[0];
    let mut plant = wishbone::experiment::simulate::build_plant(case).unwrap();
    let road = case.road.bind(plant.wheel_sites());
    let dt = case.sim.dt_s;
    let mut e0 = None;
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    // The shared stepping loop applies the scene's 0.1 m step at t = 1 s.
    wishbone::experiment::simulate::step_loop(
        plant.as_mut(),
        &road,
        dt,
        10000,
        &mut [],
        |_, t, plant, _| {
            if t > 1.0 + 1e-9 {
                let e = plant.energy().unwrap();
                let base = *e0.get_or_insert(e);
                worst = worst.max((e - base).abs());
                // Scale: the largest kinetic energy of the motion.
                let x = plant.state();
                scale = scale.max(0.5 * (241.5 * x[2] * x[2] + 41.5 * x[3] * x[3]));
            }
            Ok(())
        },
    )
    .expect("the run completes");
    worst / scale
}

#[test]
fn energy_is_conserved_without_damping() {
    let rk4 = energy_drift("rk4");
    let zoh = energy_drift("zoh");
    assert!(rk4 < 1e-7, "RK4 relative drift {rk4:e}");
    assert!(zoh < 1e-10, "ZOH relative drift {zoh:e}");
}

#[test]
fn iso8608_profile_psd_lies_in_its_class() {
    use rustfft::{num_complex::Complex, FftPlanner};
    for (class, seed) in [('A', 3u64), ('C', 11), ('E', 5)] {
        let gd0 = road::iso8608_gd_n0(class).unwrap();
        let iso = Iso8608 {
            gd_n0_m3: gd0,
            waviness: 2.0,
            n_min: 0.011,
            n_max: 2.83,
            dx_m: 0.05,
            fade_in_m: 0.0,
            seed,
        };
        let t = iso.generate(3000.0, seed);
        let n = t.z.len();
        let len = n as f64 * iso.dx_m;
        let mut buf: Vec<Complex<f64>> = t.z.iter().map(|&z| Complex::new(z, 0.0)).collect();
        FftPlanner::new().plan_fft_forward(n).process(&mut buf);
        // One-sided periodogram: G(n_k) = 2 |X_k|² dx² / L.
        let dn = 1.0 / len;
        let mut fits = Vec::new();
        // Octave bands from 0.05 to 1.6 cycles/m: fit Gd(n0) = mean of G(n)·(n/n0)².
        let mut lo = 0.05;
        while lo < 1.6 {
            let hi = 2.0 * lo;
            let (mut s, mut cnt) = (0.0, 0.0);
            for (k, x) in buf.iter().enumerate().take(n / 2).skip(1) {
                let nk = k as f64 * dn;
                if nk >= lo && nk < hi {
                    s += 2.0 * x.norm_sqr() * iso.dx_m * iso.dx_m / len * (nk / 0.1).powi(2);
                    cnt += 1.0;
                }
            }
            fits.push(s / cnt);
            lo = hi;
        }
        for f in &fits {
            // Within the class band [Gd/2, 2 Gd] and within 25 % of the class mean.
            assert!(
                *f > gd0 / 2.0 && *f < 2.0 * gd0,
                "class {class}: band fit {f:e} vs {gd0:e}"
            );
            assert!(
                (f / gd0 - 1.0).abs() < 0.25,
                "class {class}: band fit {f:e} vs {gd0:e}"
            );
        }
    }
}

#[test]
fn iso8608_is_reproducible_and_seeded() {
    let iso = Iso8608 {
        gd_n0_m3: 256e-6,
        waviness: 2.0,
        n_min: 0.011,
        n_max: 2.83,
        dx_m: 0.05,
        fade_in_m: 5.0,
        seed: 1,
    };
    let a = iso.generate(200.0, 1);
    let b = iso.generate(200.0, 1);
    let c = iso.generate(200.0, 2);
    assert_eq!(a.z, b.z);
    assert_ne!(a.z, c.z);
    assert_eq!(a.z[0], 0.0, "fades in from zero");
}

#[test]
fn exact_step_impulse_is_ct_dh_over_mw() {
    // Right after the jump the wheel velocity is c_t·Δh/m_w and nothing else has moved.
    let r = run_case("scenes/seed001_quarter_step.toml", "passive", &[]);
    let k = 1000; // t = 1.0 s at dt 1 ms
    assert!((r.record.time[k] - 1.0).abs() < 1e-12);
    let vw = r.record.get("wheel_vz_mps").unwrap()[k];
    assert!((vw - 1500.0 * 0.1 / 41.5).abs() < 1e-12, "{vw}");
    assert_eq!(
        r.record.get("wheel_z_m").unwrap()[k],
        r.record.get("wheel_z_m").unwrap()[k - 1]
    );
}

#[test]
fn decimation_keeps_every_nth_sample() {
    let full = run_case("scenes/seed001_quarter_step.toml", "passive", &[]);
    let dec = run_case(
        "scenes/seed001_quarter_step.toml",
        "passive",
        &["sim.output_dt_s=0.01"],
    );
    assert_eq!(dec.record.time.len(), 1001);
    let a = full.record.get("body_z_m").unwrap();
    let b = dec.record.get("body_z_m").unwrap();
    for (i, v) in b.iter().enumerate() {
        assert_eq!(*v, a[10 * i]);
    }
}

#[test]
fn iso8608_track_coherence_sets_the_left_right_correlation() {
    use wishbone::road::{Side, WheelSite};
    use wishbone::scene::Scene;
    let dir = tempfile::tempdir().unwrap();
    for rho in [0.0, 0.6, 0.9] {
        let text = format!(
            "[model]\ntype = \"full_car\"\npreset = \"ikenaga2000\"\n[sim]\nduration_s = 60.0\ndt_s = 0.001\n[road]\ntype = \"iso8608\"\nclass = \"C\"\nspeed_kmh = 72.0\nseed = 4\ncoherence = {rho}\n"
        );
        let p = dir.path().join("c.toml");
        std::fs::write(&p, text).unwrap();
        let sc = Scene::load(&p, &[]).unwrap();
        let sites = [
            WheelSite {
                x_m: 0.0,
                side: Side::Left,
            },
            WheelSite {
                x_m: 0.0,
                side: Side::Right,
            },
        ];
        let road = sc.cases[0].road.bind(&sites);
        let (mut z, mut v) = ([0.0; 2], [0.0; 2]);
        let (mut sl, mut sr, mut slr) = (0.0, 0.0, 0.0);
        for k in 500..60_000 {
            // Road slopes (vertical velocities): white in ISO 8608's n⁻² spectrum, so 1200 m
            // hold many independent samples; the mixing is linear, so their correlation is ρ.
            road.sample(k as f64 * 1e-3, false, &mut z, &mut v);
            sl += v[0] * v[0];
            sr += v[1] * v[1];
            slr += v[0] * v[1];
        }
        let corr = slr / (sl * sr).sqrt();
        assert!((corr - rho).abs() < 0.08, "ρ {rho}: correlation {corr}");
        assert!(
            (sr / sl - 1.0).abs() < 0.25,
            "ρ {rho}: variance ratio {}",
            sr / sl
        );
    }
    let bad = "[model]\ntype = \"full_car\"\npreset = \"ikenaga2000\"\n[sim]\nduration_s = 1.0\ndt_s = 0.001\n[road]\ntype = \"iso8608\"\nclass = \"C\"\nspeed_kmh = 72.0\ncoherence = 1.5\n";
    let p = dir.path().join("bad.toml");
    std::fs::write(&p, bad).unwrap();
    let e = Scene::load(&p, &[]).err().unwrap().to_string();
    assert!(
        e.contains("road.coherence") && e.contains("from 0 to 1"),
        "{e}"
    );
}
