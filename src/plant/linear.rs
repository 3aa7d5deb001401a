//! Linear time-invariant plants ẋ = A x + B u + g, y = C x + D u + e, stepped by RK4 or by the
//! exact zero-order-hold discretisation x⁺ = Φ x + Γ u + Γ_g (Φ = e^{A h}).

use nalgebra::{Complex, DMatrix, DVector};

use super::{Integrator, Mode, Plant};
use crate::road::{Shape, WheelRoad, WheelSite};

/// One named output y = cx·x + du·u + e.
#[derive(Debug, Clone)]
pub struct OutputRow {
    pub name: String,
    pub cx: DVector<f64>,
    pub du: DVector<f64>,
    pub e: f64,
}

/// A continuous-time linear system with an affine term (gravity).
#[derive(Debug, Clone)]
pub struct LinearSystem {
    pub a: DMatrix<f64>,
    pub b: DMatrix<f64>,
    pub g: DVector<f64>,
    pub outputs: Vec<OutputRow>,
    /// Static equilibrium state (road and inputs zero).
    pub x_eq: DVector<f64>,
}

impl LinearSystem {
    /// Eigenvalues of A; an error when A is not finite or the iteration does not converge
    /// (parameters so far out of range that the model has no meaning).
    pub fn eigenvalues(&self) -> Result<Vec<Complex<f64>>, String> {
        let bad = "the model's equations are out of numeric range (a parameter near ±1e308?): its modes cannot be computed";
        if self.a.iter().any(|v| !v.is_finite()) {
            return Err(bad.into());
        }
        let schur = self.a.clone().try_schur(f64::EPSILON, 100_000).ok_or(bad)?;
        let eig: Vec<Complex<f64>> = schur.complex_eigenvalues().iter().copied().collect();
        if eig.iter().any(|l| !(l.re.is_finite() && l.im.is_finite())) {
            return Err(bad.into());
        }
        Ok(eig)
    }

    /// Oscillatory modes (complex pairs), by ascending natural frequency. `dof_names` and
    /// `masses` label each mode by the coordinate that holds most of its kinetic energy.
    pub fn modes(&self, dof_names: &[String], masses: &[f64]) -> Vec<Mode> {
        let n = self.a.nrows();
        let nq = n / 2;
        let mut out = Vec::new();
        for lam in self.eigenvalues().unwrap_or_default() {
            if lam.im <= 1e-9 {
                continue;
            }
            // Eigenvector: the right singular vector of (A − λI) for its smallest singular value.
            let m = DMatrix::from_fn(n, n, |i, j| {
                Complex::new(self.a[(i, j)], 0.0)
                    - if i == j { lam } else { Complex::new(0.0, 0.0) }
            });
            let svd = m.svd(false, true);
            let dof = svd.v_t.as_ref().and_then(|vt| {
                let (imin, _) = svd
                    .singular_values
                    .iter()
                    .enumerate()
                    .min_by(|a, b| a.1.total_cmp(b.1))?;
                let v = vt.row(imin);
                (0..nq)
                    .map(|i| (i, v[i].norm_sqr() * masses[i]))
                    .max_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(i, _)| dof_names[i].clone())
            });
            let wn = lam.norm();
            out.push(Mode {
                freq_hz: wn / (2.0 * std::f64::consts::PI),
                damped_freq_hz: lam.im / (2.0 * std::f64::consts::PI),
                damping_ratio: -lam.re / wn,
                dof: dof.unwrap_or_default(),
            });
        }
        out.sort_by(|a, b| a.freq_hz.total_cmp(&b.freq_hz));
        out
    }

    /// Φ, Γ (per input column) and Γ_g of the zero-order-hold discretisation over `h`, from the
    /// exponential of the augmented matrix [[A, B, g], [0, 0, 0]]·h.
    pub fn zoh(&self, h: f64) -> (DMatrix<f64>, DMatrix<f64>, DVector<f64>) {
        let n = self.a.nrows();
        let m = self.b.ncols();
        let s = n + m + 1;
        let mut aug = DMatrix::zeros(s, s);
        aug.view_mut((0, 0), (n, n)).copy_from(&(&self.a * h));
        aug.view_mut((0, n), (n, m)).copy_from(&(&self.b * h));
        aug.view_mut((0, n + m), (n, 1)).copy_from(&(&self.g * h));
        let e = aug.exp();
        (
            e.view((0, 0), (n, n)).into_owned(),
            e.view((0, n), (n, m)).into_owned(),
            e.view((0, n + m), (n, 1)).column(0).into_owned(),
        )
    }
}

/// Fixed-size copy of a system for fast stepping.
#[derive(Clone)]
struct Fixed<const N: usize> {
    a: [[f64; N]; N],
    /// Input columns.
    b: Vec<[f64; N]>,
    g: [f64; N],
    /// A = [[0, I], [·, ·]] and B, g zero in the top half: a second-order system in
    /// [q; q̇], whose top half of A x is just q̇.
    second_order: bool,
}

impl<const N: usize> Fixed<N> {
    fn new(a: &DMatrix<f64>, b: &DMatrix<f64>, g: &DVector<f64>) -> Self {
        let mut fa = [[0.0; N]; N];
        for (i, row) in fa.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = a[(i, j)];
            }
        }
        let fb: Vec<[f64; N]> = (0..b.ncols())
            .map(|j| std::array::from_fn(|i| b[(i, j)]))
            .collect();
        let h = N / 2;
        let second_order = N % 2 == 0
            && (0..h).all(|i| {
                (0..N).all(|j| fa[i][j] == if j == h + i { 1.0 } else { 0.0 })
                    && g[i] == 0.0
                    && fb.iter().all(|c| c[i] == 0.0)
            });
        Fixed {
            a: fa,
            b: fb,
            g: std::array::from_fn(|i| g[i]),
            second_order,
        }
    }

    /// B u + g.
    #[inline]
    fn bu(&self, u: &[f64]) -> [f64; N] {
        let mut y = self.g;
        for (col, &uj) in self.b.iter().zip(u) {
            if uj != 0.0 {
                for i in 0..N {
                    y[i] += col[i] * uj;
                }
            }
        }
        y
    }

    /// A x + bu, over fixed sizes the compiler unrolls (slices, not a skipped iterator).
    #[inline]
    fn ax(&self, x: &[f64; N], bu: &[f64; N]) -> [f64; N] {
        let mut y = *bu;
        let start = if self.second_order {
            let h = N / 2;
            for i in 0..h {
                y[i] += x[h + i];
            }
            h
        } else {
            0
        };
        for (yi, row) in y[start..].iter_mut().zip(&self.a[start..]) {
            let mut acc = 0.0;
            for (a, xj) in row.iter().zip(x) {
                acc += a * xj;
            }
            *yi += acc;
        }
        y
    }
}

/// Total mechanical energy (J) of a state and the road heights under the wheels.
pub type EnergyFn = std::sync::Arc<dyn Fn(&[f64], &[f64]) -> f64 + Send + Sync>;

/// What a lumped plant knows about itself beyond its matrices.
#[derive(Clone)]
pub struct Description {
    pub kind: String,
    pub dof_names: Vec<String>,
    pub masses: Vec<f64>,
    pub wheel_sites: Vec<WheelSite>,
    pub actuators: Vec<String>,
    /// Extra inputs: a time profile and gain each (e.g. a pitch moment in N·m).
    pub extras: Vec<(Shape, f64)>,
    /// Static equilibrium values to report (name, value).
    pub statics: Vec<(String, f64)>,
    /// Energy function of (state, road heights), when the plant defines one.
    pub energy: Option<EnergyFn>,
}

/// A linear plant of state dimension N.
#[derive(Clone)]
pub struct LinearPlant<const N: usize> {
    desc: Description,
    sys: LinearSystem,
    cont: Fixed<N>,
    integrator: Integrator,
    /// ZOH matrices for the nominal step.
    zoh: Option<(f64, Fixed<N>)>,
    names: Vec<String>,
    c: Vec<[f64; N]>,
    /// Non-zero entries (input index, coefficient) of each output's D row.
    d: Vec<Vec<(usize, f64)>>,
    e: Vec<f64>,
    x: [f64; N],
    /// Current input vector: road z, road ż, actuator forces, extras.
    u: Vec<f64>,
    /// The time at which the road part of `u` holds (the end of the last step, after any
    /// jump there): the next step starting then need not sample the road again.
    t_u: f64,
    nw: usize,
    na: usize,
}

impl<const N: usize> LinearPlant<N> {
    pub fn new(desc: Description, sys: LinearSystem, integrator: Integrator) -> Self {
        assert_eq!(sys.a.nrows(), N);
        let cont = Fixed::new(&sys.a, &sys.b, &sys.g);
        let names = sys.outputs.iter().map(|o| o.name.clone()).collect();
        let c = sys
            .outputs
            .iter()
            .map(|o| std::array::from_fn(|i| o.cx[i]))
            .collect();
        let d = sys
            .outputs
            .iter()
            .map(|o| {
                o.du.iter()
                    .enumerate()
                    .filter(|(_, v)| **v != 0.0)
                    .map(|(j, v)| (j, *v))
                    .collect()
            })
            .collect();
        let e = sys.outputs.iter().map(|o| o.e).collect();
        let nw = desc.wheel_sites.len();
        let na = desc.actuators.len();
        let m = sys.b.ncols();
        let x = std::array::from_fn(|i| sys.x_eq[i]);
        LinearPlant {
            desc,
            sys,
            cont,
            integrator,
            zoh: None,
            names,
            c,
            d,
            e,
            x,
            u: vec![0.0; m],
            t_u: f64::NAN,
            nw,
            na,
        }
    }

    /// Φ x + Γ u + Γ_g over a step `h`: the cached matrices for the nominal step, fresh ones
    /// for an odd step (split at a road jump).
    fn zoh_step(&self, h: f64, u: &[f64]) -> [f64; N] {
        match &self.zoh {
            Some((hh, f)) if (hh - h).abs() <= 1e-9 * hh => f.ax(&self.x, &f.bu(u)),
            _ => {
                let (phi, gam, gg) = self.sys.zoh(h);
                let f = Fixed::<N>::new(&phi, &gam, &gg);
                f.ax(&self.x, &f.bu(u))
            }
        }
    }

    /// Fill the road and extra parts of `u` at time t (actuator part left as is).
    #[inline(always)]
    fn inputs_at(&self, t: f64, left: bool, road: &WheelRoad, u: &mut [f64]) {
        let (z, rest) = u.split_at_mut(self.nw);
        road.sample(t, left, z, &mut rest[..self.nw]);
        self.extras_at(t, left, u);
    }

    #[inline(always)]
    fn extras_at(&self, t: f64, left: bool, u: &mut [f64]) {
        for (k, (shape, gain)) in self.desc.extras.iter().enumerate() {
            u[2 * self.nw + self.na + k] = gain * shape.eval(t, left).0;
        }
    }

    /// Inputs at the start of a step at `t` (right limit): reuse the end of the last step
    /// when it ended at `t` (continuous roads; jumps were added by `jump`).
    #[inline(always)]
    fn inputs_start(&mut self, t: f64, road: &WheelRoad, u: &mut [f64]) {
        if (t - self.t_u).abs() <= 1e-12 * t.abs().max(1.0) {
            self.extras_at(t, false, u);
        } else {
            self.inputs_at(t, false, road, u);
        }
    }
}

impl<const N: usize> Plant for LinearPlant<N> {
    fn kind(&self) -> &str {
        &self.desc.kind
    }
    fn signals(&self) -> &[String] {
        &self.names
    }
    fn wheel_sites(&self) -> &[WheelSite] {
        &self.desc.wheel_sites
    }
    fn actuators(&self) -> &[String] {
        &self.desc.actuators
    }

    fn reset(&mut self, road: &WheelRoad, dt: f64) -> Result<(), String> {
        self.x = std::array::from_fn(|i| self.sys.x_eq[i]);
        let mut u = std::mem::take(&mut self.u);
        u.iter_mut().for_each(|v| *v = 0.0);
        self.inputs_at(0.0, false, road, &mut u);
        self.u = u;
        self.t_u = 0.0;
        if self.integrator == Integrator::Zoh
            && self
                .zoh
                .as_ref()
                .is_none_or(|z| (z.0 - dt).abs() > 1e-9 * dt)
        {
            let (phi, gam, gg) = self.sys.zoh(dt);
            self.zoh = Some((dt, Fixed::new(&phi, &gam, &gg)));
        }
        Ok(())
    }

    fn step(&mut self, t: f64, h: f64, road: &WheelRoad, actuator_n: &[f64]) {
        let mut u = std::mem::take(&mut self.u);
        let a0 = 2 * self.nw;
        u[a0..a0 + self.na].copy_from_slice(actuator_n);
        match self.integrator {
            Integrator::Rk4 => {
                // u at the start (right limit), the middle and the end (left limit).
                self.inputs_start(t, road, &mut u);
                let b0 = self.cont.bu(&u);
                self.inputs_at(t + 0.5 * h, false, road, &mut u);
                let bm = self.cont.bu(&u);
                self.inputs_at(t + h, true, road, &mut u);
                let b1 = self.cont.bu(&u);
                let k1 = self.cont.ax(&self.x, &b0);
                let x2: [f64; N] = std::array::from_fn(|i| self.x[i] + 0.5 * h * k1[i]);
                let k2 = self.cont.ax(&x2, &bm);
                let x3: [f64; N] = std::array::from_fn(|i| self.x[i] + 0.5 * h * k2[i]);
                let k3 = self.cont.ax(&x3, &bm);
                let x4: [f64; N] = std::array::from_fn(|i| self.x[i] + h * k3[i]);
                let k4 = self.cont.ax(&x4, &b1);
                for i in 0..N {
                    self.x[i] += h / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
                }
            }
            Integrator::Zoh => {
                self.inputs_start(t, road, &mut u);
                self.x = self.zoh_step(h, &u);
                self.inputs_at(t + h, true, road, &mut u);
            }
        }
        self.u = u;
        self.t_u = t + h;
    }

    fn jump(&mut self, wheel: usize, dz: f64) {
        // The road velocity input is an impulse dz·δ(t): the state jumps by B_v·dz.
        let col = &self.cont.b[self.nw + wheel];
        for (x, b) in self.x.iter_mut().zip(col) {
            *x += b * dz;
        }
        self.u[wheel] += dz;
    }

    fn outputs(&self, out: &mut [f64]) {
        for (k, o) in out.iter_mut().enumerate() {
            *o = self.signal(k);
        }
    }

    fn snapshot_len(&self) -> usize {
        N + self.u.len()
    }

    fn snapshot(&self, out: &mut [f64]) {
        out[..N].copy_from_slice(&self.x);
        out[N..].copy_from_slice(&self.u);
    }

    fn signals_from_snapshots(&self, snaps: &[f64]) -> Vec<Vec<f64>> {
        let w = self.snapshot_len();
        let n = snaps.len() / w;
        // Columns of the state and input, then each signal as a sum of scaled columns.
        let cols: Vec<Vec<f64>> = (0..w)
            .map(|j| (0..n).map(|i| snaps[i * w + j]).collect())
            .collect();
        (0..self.names.len())
            .map(|k| {
                let mut y = vec![self.e[k]; n];
                let terms = self.c[k].iter().enumerate().map(|(i, c)| (i, *c));
                let inputs = self.d[k].iter().map(|&(j, d)| (N + j, d));
                for (j, a) in terms.chain(inputs).filter(|t| t.1 != 0.0) {
                    for (yi, xi) in y.iter_mut().zip(&cols[j]) {
                        *yi += a * xi;
                    }
                }
                y
            })
            .collect()
    }

    #[inline]
    fn signal(&self, k: usize) -> f64 {
        let mut y = self.e[k]
            + self.c[k]
                .iter()
                .zip(&self.x)
                .map(|(c, x)| c * x)
                .sum::<f64>();
        for &(j, dj) in &self.d[k] {
            y += dj * self.u[j];
        }
        y
    }

    fn static_report(&self) -> Vec<(String, f64)> {
        self.desc.statics.clone()
    }

    fn modes(&self) -> Vec<Mode> {
        self.sys.modes(&self.desc.dof_names, &self.desc.masses)
    }

    fn check_dt(&self, dt: f64) -> Result<(), String> {
        let eig = self.sys.eigenvalues()?;
        let (lam_max, im_max) = eig.iter().fold((0.0f64, 0.0f64), |(a, b), l| {
            (a.max(l.norm()), b.max(l.im.abs()))
        });
        match self.integrator {
            // RK4's stability region reaches |λh| ≈ 2.78 on the real axis, 2.83 on the imaginary.
            Integrator::Rk4 if dt * lam_max > 2.78 => Err(format!(
                "dt {dt} s is above the RK4 stability limit {:.3e} s for the stiffest mode (|λ| = {lam_max:.1} rad/s)",
                2.78 / lam_max
            )),
            // The exact discretisation is stable at any step, but cannot resolve a mode above
            // the Nyquist frequency of the step.
            Integrator::Zoh if dt * im_max >= std::f64::consts::PI => Err(format!(
                "dt {dt} s cannot resolve the fastest mode ({:.2} Hz): the step must be below {:.3e} s",
                im_max / (2.0 * std::f64::consts::PI),
                std::f64::consts::PI / im_max
            )),
            _ => Ok(()),
        }
    }

    fn energy(&self) -> Option<f64> {
        self.desc
            .energy
            .as_ref()
            .map(|f| f(&self.x, &self.u[..self.nw]))
    }

    /// No end-of-step work: the guard alone, in the same call.
    #[inline]
    fn close_step(&mut self, _dt: f64) -> Option<String> {
        self.divergence()
    }

    #[inline]
    fn divergence(&self) -> Option<String> {
        // One pass in the common case (a NaN fails the comparison too).
        if self.x.iter().all(|v| v.abs() <= 1e3) {
            return None;
        }
        if self.x.iter().any(|v| !v.is_finite()) {
            return Some("the state is no longer finite".into());
        }
        // Nothing in a car moves a kilometre or at a kilometre per second.
        if let Some(i) = self.x.iter().position(|v| v.abs() > 1e3) {
            let n = N / 2;
            let what = if i < n { "coordinate" } else { "velocity" };
            return Some(format!(
                "{what} of {} ran away to {:.3e}",
                self.desc.dof_names[i % n],
                self.x[i]
            ));
        }
        None
    }

    fn boxed_clone(&self) -> Box<dyn Plant> {
        Box::new(self.clone())
    }

    fn duplicate(&self) -> Option<Box<dyn Plant>> {
        Some(Box::new(self.clone()))
    }

    fn state(&self) -> Vec<f64> {
        self.x.to_vec()
    }
}

/// Box a system as a fixed-size plant; N is the state dimension.
pub fn boxed(
    desc: Description,
    sys: LinearSystem,
    integrator: Integrator,
) -> Result<Box<dyn Plant>, String> {
    Ok(match sys.a.nrows() {
        2 => Box::new(LinearPlant::<2>::new(desc, sys, integrator)),
        4 => Box::new(LinearPlant::<4>::new(desc, sys, integrator)),
        8 => Box::new(LinearPlant::<8>::new(desc, sys, integrator)),
        14 => Box::new(LinearPlant::<14>::new(desc, sys, integrator)),
        n => return Err(format!("no linear plant of state dimension {n}")),
    })
}
