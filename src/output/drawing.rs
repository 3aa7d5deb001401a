//! Geometry for drawing a corner as what it is: a spring as a coil, a damper as body and rod, a
//! tyre as a torus, and the colour scales of forces. Points in m (world or link frame, as
//! given); pure functions, so the viewer's pictures can be tested without a viewer.

/// A unit vector and two unit vectors perpendicular to it.
fn basis(a: [f64; 3]) -> ([f64; 3], [f64; 3], [f64; 3]) {
    let n = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt().max(1e-12);
    let u = [a[0] / n, a[1] / n, a[2] / n];
    // Any vector not along u, then Gram–Schmidt.
    let t = if u[2].abs() < 0.9 {
        [0.0, 0.0, 1.0]
    } else {
        [1.0, 0.0, 0.0]
    };
    let d = t[0] * u[0] + t[1] * u[1] + t[2] * u[2];
    let e1 = [t[0] - d * u[0], t[1] - d * u[1], t[2] - d * u[2]];
    let m = (e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]).sqrt();
    let e1 = [e1[0] / m, e1[1] / m, e1[2] / m];
    let e2 = [
        u[1] * e1[2] - u[2] * e1[1],
        u[2] * e1[0] - u[0] * e1[2],
        u[0] * e1[1] - u[1] * e1[0],
    ];
    (u, e1, e2)
}

fn f32x3(v: [f64; 3]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

/// The viewer's coil spring from `bottom` to `top` (6.5 turns of 45 mm radius, 10 points a
/// turn): one drawing for a simulation's springs and a kinematics sweep's.
pub fn coil(bottom: [f64; 3], top: [f64; 3]) -> Vec<[f32; 3]> {
    helix(bottom, top, 0.045, 6.5, 10)
}

/// A coil spring from `bottom` to `top`: `coils` turns of radius `radius` between short
/// straight ends (6 % of the length each), `per_coil` points a turn.
pub fn helix(
    bottom: [f64; 3],
    top: [f64; 3],
    radius: f64,
    coils: f64,
    per_coil: usize,
) -> Vec<[f32; 3]> {
    let d = [top[0] - bottom[0], top[1] - bottom[1], top[2] - bottom[2]];
    let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
    let (u, e1, e2) = basis(d);
    let n = (coils * per_coil as f64).ceil() as usize;
    let mut pts = vec![f32x3(bottom)];
    for i in 0..=n {
        let t = i as f64 / n as f64;
        let phi = std::f64::consts::TAU * coils * t;
        let h = len * (0.06 + 0.88 * t);
        let (c, s) = (radius * phi.cos(), radius * phi.sin());
        pts.push(f32x3(std::array::from_fn(|k| {
            bottom[k] + u[k] * h + e1[k] * c + e2[k] * s
        })));
    }
    pts.push(f32x3(top));
    pts
}

/// A damper from `bottom` (body end) to `top` (rod end), designed `design` m long: the body
/// is 55 % of the design length from the bottom, the rod the same from the top (they overlap
/// inside). Returns (body, rod) as segments.
pub fn damper(bottom: [f64; 3], top: [f64; 3], design: f64) -> ([[f32; 3]; 2], [[f32; 3]; 2]) {
    let d = [top[0] - bottom[0], top[1] - bottom[1], top[2] - bottom[2]];
    let (u, ..) = basis(d);
    let body = 0.55 * design;
    let along = |p: [f64; 3], s: f64| f32x3(std::array::from_fn(|k| p[k] + u[k] * s));
    (
        [f32x3(bottom), along(bottom, body)],
        [f32x3(top), along(top, -body)],
    )
}

/// A triangle mesh: vertices, vertex normals and triangles (indices into the vertices).
pub type Mesh = (Vec<[f32; 3]>, Vec<[f32; 3]>, Vec<[u32; 3]>);

/// A torus about `axis` through the origin: tube centre radius `major`, tube radius `minor`,
/// `nu` segments around the axis and `nv` around the tube. Returns vertices, normals and
/// triangles.
pub fn torus(axis: [f64; 3], major: f64, minor: f64, nu: usize, nv: usize) -> Mesh {
    let (a, e1, e2) = basis(axis);
    let (mut v, mut n, mut t) = (Vec::new(), Vec::new(), Vec::new());
    for i in 0..nu {
        let th = std::f64::consts::TAU * i as f64 / nu as f64;
        let radial: [f64; 3] = std::array::from_fn(|k| th.cos() * e1[k] + th.sin() * e2[k]);
        for j in 0..nv {
            let ph = std::f64::consts::TAU * j as f64 / nv as f64;
            let normal: [f64; 3] = std::array::from_fn(|k| ph.cos() * radial[k] + ph.sin() * a[k]);
            v.push(f32x3(std::array::from_fn(|k| {
                major * radial[k] + minor * normal[k]
            })));
            n.push(f32x3(normal));
        }
    }
    let idx = |i: usize, j: usize| ((i % nu) * nv + (j % nv)) as u32;
    for i in 0..nu {
        for j in 0..nv {
            t.push([idx(i, j), idx(i + 1, j), idx(i + 1, j + 1)]);
            t.push([idx(i, j), idx(i + 1, j + 1), idx(i, j + 1)]);
        }
    }
    (v, n, t)
}

/// Colour of a spring at force `f` against its static force: blue unloaded, green at the
/// static load, red at twice it.
pub fn spring_colour(f: f64, static_n: f64) -> [u8; 3] {
    let r = (f / static_n.abs().max(1.0)).clamp(0.0, 2.0);
    if r < 1.0 {
        [40, (80.0 + 120.0 * r) as u8, (230.0 - 130.0 * r) as u8]
    } else {
        let s = r - 1.0;
        [
            (40.0 + 200.0 * s) as u8,
            (200.0 - 130.0 * s) as u8,
            (100.0 - 60.0 * s) as u8,
        ]
    }
}

/// Colour of a damper body at force `f`: grey at rest, orange in bump, violet in rebound,
/// full at 3 kN.
pub fn damper_colour(f: f64) -> [u8; 3] {
    let s = (f.abs() / 3000.0).clamp(0.0, 1.0);
    let (r, g, b) = if f >= 0.0 {
        (110.0 + 140.0 * s, 110.0 + 40.0 * s, 110.0 - 80.0 * s)
    } else {
        (110.0 + 60.0 * s, 110.0 - 60.0 * s, 110.0 + 120.0 * s)
    };
    [r as u8, g as u8, b as u8]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_helix_spans_its_line_at_its_radius() {
        let p = helix([0.0, 0.0, 0.0], [0.0, 0.0, 0.4], 0.05, 6.0, 12);
        assert_eq!(p[0], [0.0, 0.0, 0.0]);
        assert_eq!(*p.last().unwrap(), [0.0, 0.0, 0.4]);
        for q in &p[1..p.len() - 1] {
            let r = (q[0] * q[0] + q[1] * q[1]).sqrt();
            assert!((r - 0.05).abs() < 1e-6, "{r}");
            assert!(q[2] > 0.02 && q[2] < 0.38);
        }
    }

    #[test]
    fn a_torus_has_its_radii() {
        let (v, n, t) = torus([0.0, 1.0, 0.0], 0.2, 0.1, 24, 8);
        assert_eq!(v.len(), 24 * 8);
        assert_eq!(t.len(), 2 * 24 * 8);
        for (p, m) in v.iter().zip(&n) {
            // Back along the normal by the tube radius lands on the tube's centre circle.
            let c = [p[0] - 0.1 * m[0], p[1] - 0.1 * m[1], p[2] - 0.1 * m[2]];
            let r = (c[0] * c[0] + c[2] * c[2]).sqrt();
            assert!((r - 0.2).abs() < 1e-6 && c[1].abs() < 1e-6);
        }
    }

    #[test]
    fn a_damper_body_and_rod_overlap_inside() {
        let (b, r) = damper([0.0, 0.0, 0.0], [0.0, 0.0, 0.5], 0.5);
        assert!((b[1][2] - 0.275).abs() < 1e-6);
        assert!((r[1][2] - 0.225).abs() < 1e-6);
    }
}
