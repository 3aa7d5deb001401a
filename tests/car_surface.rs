//! The car driving on the road as a surface (`road_contact = "surface"`): each tyre a ball on
//! its own track, the rear tracks after the wheelbase delay. Against closed forms (a wheel
//! rolling onto a step rides the edge at its loaded radius), against the car on posts where
//! the radius cannot matter (a long smooth bump), and still on a level road.

mod common;
use common::*;

use wishbone::model::car;
use wishbone::model::mechanism::Mechanism;
use wishbone::plant::car::CarPlant;
use wishbone::plant::multibody::Contact;
use wishbone::plant::{Draw3d, Plant};
use wishbone::road::{Mode, Road, Shape, Track};

fn car_on(contact: Contact, tyre_rate: Option<f64>) -> (CarPlant, Mechanism) {
    let (spec, mut front, mut rear) = car::read(&root().join("cars/passenger.toml")).unwrap();
    if let Some(k) = tyre_rate {
        for m in [&mut front, &mut rear] {
            m.tire.as_mut().unwrap().stiffness = k;
        }
    }
    let opts = wishbone::plant::multibody::Options {
        contact,
        ..wishbone::plant::car::tree_options(9.81)
    };
    let p = CarPlant::new(&spec, &front, &rear, opts).expect("the car builds");
    (
        p,
        wishbone::kinematics::car::assemble(&spec, &front, &rear).unwrap(),
    )
}

/// World position of a link's frame now, from the 3D frame.
fn link_at(p: &CarPlant, name: &str) -> [f64; 3] {
    let f = p.frame3d();
    f.links.iter().find(|l| l.0 == name).unwrap().1
}

/// Run at `dt` for `steps`, calling `f` after each step with its index.
fn run(p: &mut CarPlant, road: Road, dt: f64, steps: usize, mut f: impl FnMut(usize, &CarPlant)) {
    let wr = road.bind(p.wheel_sites());
    let mut k = 0;
    wishbone::experiment::simulate::step_loop(p, &wr, dt, steps, &mut [], |_, _, p, _| {
        f(k, p);
        k += 1;
        Ok(())
    })
    .expect("the car runs");
}

/// On a level road at 72 km/h the car on its surfaces stays where it started: heave, pitch,
/// roll and the deflections within a micrometre over 10 s, the chassis not moving along the
/// road (the drive holds the patches) and the tyres carrying the static loads.
#[test]
fn the_car_on_a_level_surface_stays_still() {
    let (mut p, mech) = car_on(Contact::Surface, None);
    let loads = p.statics.tire_load_n;
    let chassis = mech.links[1].name.clone();
    let x0 = link_at(&p, &chassis);
    let (mut still, mut worst_x) = (Stillness::default(), 0.0f64);
    let road = Road::with_track(Mode::Distance { speed_mps: 20.0 }, Shape::Flat, Track::Both);
    run(&mut p, road, 1e-3, 10_000, |_, p| {
        still.record(p);
        let x = link_at(p, &chassis);
        worst_x = worst_x.max((x[0] - x0[0]).abs().max((x[1] - x0[1]).abs()));
    });
    let (f, worst) = (still.start_loads.unwrap(), still.drift);
    eprintln!(
        "surface, level road: largest drift {worst:.2e}, chassis x/y {worst_x:.2e} m; loads {f:?} vs statics {loads:?}"
    );
    assert_start_loads(&f, &loads);
    assert!(worst <= 1e-6, "{worst}");
    assert!(worst_x <= 1e-6, "{worst_x} m along the road");
}

/// A wheel rolling onto a step of height h rides on the edge at its loaded radius
/// R' = R − δ: its centre rises by max(0, h + √(R'² − d²) − R'), d the distance to the edge
/// (the closed form of the corner's test, here on the free car). A stiff tyre at 1 km/h on
/// the left track only: the front left follows the envelope; the rear left meets the same
/// edge the wheelbase later; the right wheels stay on level road.
#[test]
fn the_car_rolls_onto_a_step_on_its_tyres_radius() {
    let kt = 2.0e6;
    let (mut p, mech) = car_on(Contact::Surface, Some(kt));
    let r = mech.tires[0].radius;
    let wheel = |k: usize| mech.links[mech.tires[k].link].name.clone();
    let (fl, rl, fr) = (wheel(0), wheel(2), wheel(1));
    let (x_fl0, x_rl0, z_fl0, z_rl0, z_fr0) = {
        let (a, b, c) = (link_at(&p, &fl), link_at(&p, &rl), link_at(&p, &fr));
        (a[0], b[0], a[2], b[2], c[2])
    };
    let wheelbase = x_fl0 - x_rl0;
    // The heightfield's 2 mm cells put the step's top corner on the first grid point past the
    // edge: an edge a hair before one puts the corner on it.
    let (h, edge, v, dt) = (0.02, 0.4 - 1e-7, 1.0 / 3.6, 1e-3);
    let road = Road::with_track(
        Mode::Distance { speed_mps: v },
        Shape::Step {
            height: h,
            at: edge,
            rise: 0.0,
        },
        Track::Left,
    );
    let steps = ((edge + wheelbase + 0.4) / v / dt) as usize;
    let (mut worst, mut peak, mut r_loaded) = (0.0f64, 0.0f64, None);
    let (mut half_front, mut half_rear, mut right) = (None, None, 0.0f64);
    run(&mut p, road, dt, steps, |k, p| {
        let t = (k + 1) as f64 * dt;
        let r = *r_loaded.get_or_insert_with(|| r - sig(p, "fl_tire_force_n") / kt);
        let (a, b) = (link_at(p, &fl), link_at(p, &rl));
        let rise = a[2] - z_fl0;
        // Where on the road each wheel is when it has risen by half the step: the front's
        // road coordinate, the rear's on the same road (its track the wheelbase behind).
        if rise > 0.5 * h && half_front.is_none() {
            half_front = Some(v * t + a[0] - x_fl0);
        }
        if b[2] - z_rl0 > 0.5 * h && half_rear.is_none() {
            half_rear = Some(v * t - wheelbase + b[0] - x_rl0);
        }
        right = right.max((link_at(p, &fr)[2] - z_fr0).abs());
        // The road coordinate under the wheel, its own fore-aft motion included.
        let d = edge - (v * t + a[0] - x_fl0);
        if !(-0.05..r).contains(&d) {
            return;
        }
        let expect = step_envelope(h, r, d);
        peak = peak.max(rise);
        worst = worst.max((rise - expect).abs());
    });
    let (xf, xr) = (half_front.unwrap(), half_rear.unwrap());
    eprintln!(
        "car on a step: front left {worst:e} m from the loaded-radius envelope (peak {peak:.4} m); \
         half rise at road {xf:.4} m front, {xr:.4} m rear; right front moved {right:.2e} m"
    );
    assert!(peak > 0.9 * h, "the wheel climbs the step: {peak}");
    // As on the corner: the tyre's compliance under the changing load and the tilt of the
    // force at the edge, within 1 mm (a post would jump the full 20 mm at the edge).
    assert!(worst < 1e-3, "{worst} m from the envelope");
    // The rear left meets the same edge where the front did, the wheelbase later.
    // Within two samples' travel (0.28 mm each at 1 km/h); measured 0.4 mm.
    assert!((xr - xf).abs() < 5.6e-4, "rear at {xr} m, front at {xf} m");
    // The left track's step reaches the right front through the body only: measured 8.3e-5 m.
    assert!(right < 2e-4, "the right front moved {right} m");
}

/// Over a bump long beside the tyre (40 mm over 5 m, curvature radius ≥ 30 m against 0.3 m)
/// the ball's envelope is the profile itself: the car on surfaces follows the car on posts.
#[test]
fn on_a_long_bump_the_surface_drives_like_the_posts() {
    let road = || {
        Road::with_track(
            Mode::Distance { speed_mps: 15.0 },
            Shape::Cosine {
                height: 0.04,
                at: 2.0,
                length: 15.0,
            },
            Track::Left,
        )
    };
    let names = [
        "heave_m",
        "pitch_rad",
        "roll_rad",
        "fl_susp_defl_m",
        "rl_susp_defl_m",
    ];
    let mut runs = Vec::new();
    for contact in [Contact::Post, Contact::Surface] {
        let (mut p, _) = car_on(contact, None);
        let mut out = vec![Vec::new(); names.len()];
        run(&mut p, road(), 1e-3, 1600, |_, p| {
            for (o, n) in out.iter_mut().zip(names) {
                o.push(sig(p, n));
            }
        });
        runs.push(out);
    }
    for (j, n) in names.iter().enumerate() {
        let e = nrmse(&runs[1][j], &runs[0][j]);
        eprintln!(
            "long bump, surface against posts: NRMSE {n} {:.3} %",
            100.0 * e
        );
        assert!(e < 0.02, "{n}: {e}");
    }
}

/// The guard against a silent wrong answer: a wheel below its road by more than the tyre's
/// radius, or off its strip sideways, is reported (and the run stops with that as its cause).
#[test]
fn a_wheel_through_or_off_its_road_is_reported() {
    use wishbone::plant::road_surface::RoadSurface;
    type V = rapier3d_f64::math::Vector;
    let road =
        Road::with_track(Mode::Distance { speed_mps: 10.0 }, Shape::Flat, Track::Both).bind(&[
            wishbone::road::WheelSite {
                x_m: 0.0,
                side: wishbone::road::Side::Left,
            },
        ]);
    let (r, axis) = (0.3, V::new(0.0, 1.0, 0.0));
    let centre = |y: f64, z: f64| V::new(1.0, y, z);
    let mut s = RoadSurface::new(&road, 0, 10.0, 0.0, r, centre(0.7, 0.29), axis).unwrap();
    let touch = s.touch().expect("touching at 10 mm deflection");
    assert!((touch.depth - 0.01).abs() < 1e-9, "{touch:?}");
    assert!(s.lost().is_none());
    for (y, z, want) in [
        (0.7, -0.02, "fell through"),
        (0.7 + 0.6, 0.29, "sideways"),
        (0.7, 0.2, ""),
    ] {
        s.advance(&road, 0.1, 1e-3, centre(y, z), axis).unwrap();
        match s.lost() {
            Some(why) => assert!(!want.is_empty() && why.contains(want), "{y} {z}: {why}"),
            None => assert!(want.is_empty(), "{y} {z}: not reported"),
        }
    }
}
