//! Pacejka's Magic Formula 6.1: the steady-state forces and aligning moment of a tyre from its
//! load, slips and inclination (Pacejka, *Tire and Vehicle Dynamics*, 3rd ed., 2012, §4.3.2,
//! equations 4.E1–4.E78; no turn slip: every ζ is 1). TNO's ISO W axes at the contact point
//! (x heading, y left, z up); κ = −V_sx/|V_cx|, tan α = V_sy/|V_cx|, γ positive top to the
//! right. Where the published forms differ we take: the trail slope
//! Bt = (QBZ1 + QBZ2 dfz + QBZ3 dfz²)(1 + QBZ4 γ* + QBZ5 |γ*|)·λKyα/λ*μy (the keys' own
//! descriptions: "with camber", "with absolute camber"); F′y = Gyκ·Fy0 in the combined
//! aligning moment; λ′μ = Aμ λ*μ/(1 + (Aμ − 1) λ*μ) with Aμ = 10; small constants
//! ε = 1e-6 (εx, εy, εK in N or N/rad, εV in m/s), εK taking the sign of Kyα.
//! `tests/reference/magic_formula.py` is an implementation written apart from the same
//! equations; `tests/tire.rs` holds this one to it.

use crate::model::tire::Mf61;

/// The inputs of one evaluation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MfInput {
    /// Normal load, N (none at or below zero: every output 0).
    pub fz: f64,
    /// Longitudinal slip (κ, positive driving).
    pub kappa: f64,
    /// Slip angle, rad (ISO W: positive when sliding left).
    pub alpha: f64,
    /// Inclination angle, rad (positive top to the right).
    pub gamma: f64,
    /// The contact centre's forward speed V_cx (m/s) and its speed |V_c| in the road plane:
    /// they give sgn(V_cx) and cos′α = V_cx/(|V_c| + εV).
    pub vcx: f64,
    pub vc: f64,
}

/// The forces and moment, and the stiffnesses and relaxation lengths at this load.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MfOutput {
    /// Longitudinal and lateral force (N) and aligning moment (N·m), ISO W.
    pub fx: f64,
    pub fy: f64,
    pub mz: f64,
    /// Pure-slip forces Fx0, Fy0 (N).
    pub fx0: f64,
    pub fy0: f64,
    /// Longitudinal slip stiffness Kxκ (N) and cornering stiffness Kyα (N/rad, negative for
    /// an ISO file) at zero slip and this load and inclination.
    pub kxk: f64,
    pub kya: f64,
    /// Relaxation lengths, m (longitudinal σκ, lateral σα).
    pub sigma_kappa: f64,
    pub sigma_alpha: f64,
}

const EPS: f64 = 1e-6;
const A_MU: f64 = 10.0;

fn sgn(x: f64) -> f64 {
    if x < 0.0 {
        -1.0
    } else {
        1.0
    }
}

/// y = D sin[C atan{B x − E(B x − atan(B x))}]
fn sine_form(b: f64, c: f64, d: f64, e: f64, x: f64) -> f64 {
    let bx = b * x;
    d * (c * (bx - e * (bx - bx.atan())).atan()).sin()
}

/// y = D cos[C atan{B x − E(B x − atan(B x))}]
fn cosine_form(b: f64, c: f64, d: f64, e: f64, x: f64) -> f64 {
    let bx = b * x;
    d * (c * (bx - e * (bx - bx.atan())).atan()).cos()
}

/// Evaluate MF 6.1 for a tyre measured on the side it is mounted on (mirror the inputs and
/// outputs for the other side: [`evaluate_mounted`]).
pub fn evaluate(p: &Mf61, inp: &MfInput) -> MfOutput {
    let fz = inp.fz;
    if fz <= 0.0 || !fz.is_finite() {
        return MfOutput::default();
    }
    let (kappa, gamma) = (inp.kappa, inp.gamma);
    // Common (4.E1–4.E8).
    let fz0p = p.fnomin * p.lfzo;
    let dfz = fz / fz0p - 1.0;
    let dpi = p.inflpres / p.nompres - 1.0;
    let s_vcx = sgn(inp.vcx);
    let alpha_s = inp.alpha.tan() * s_vcx;
    let gs = gamma.sin();
    let cos_a = inp.vcx / (inp.vc + EPS);
    let lmux_s = p.lmux;
    let lmuy_s = p.lmuy;
    let lmux_p = A_MU * lmux_s / (1.0 + (A_MU - 1.0) * lmux_s);
    let lmuy_p = A_MU * lmuy_s / (1.0 + (A_MU - 1.0) * lmuy_s);

    // Longitudinal, pure slip (4.E9–4.E18).
    let shx = (p.phx1 + p.phx2 * dfz) * p.lhx;
    let kx = kappa + shx;
    let cx = p.pcx1 * p.lcx;
    let mux = (p.pdx1 + p.pdx2 * dfz)
        * (1.0 + p.ppx3 * dpi + p.ppx4 * dpi * dpi)
        * (1.0 - p.pdx3 * gamma * gamma)
        * lmux_s;
    let dx = mux * fz;
    let ex =
        ((p.pex1 + p.pex2 * dfz + p.pex3 * dfz * dfz) * (1.0 - p.pex4 * sgn(kx)) * p.lex).min(1.0);
    let kxk = fz
        * (p.pkx1 + p.pkx2 * dfz)
        * (p.pkx3 * dfz).exp()
        * (1.0 + p.ppx1 * dpi + p.ppx2 * dpi * dpi)
        * p.lkx;
    let bx = kxk / (cx * dx + EPS);
    let svx = fz * (p.pvx1 + p.pvx2 * dfz) * p.lvx * lmux_p;
    let fx0 = sine_form(bx, cx, dx, ex, kx) + svx;

    // Lateral, pure slip (4.E19–4.E30).
    let kyg0 = fz * (p.pky6 + p.pky7 * dfz) * (1.0 + p.ppy5 * dpi) * p.lkyc;
    let kya = p.pky1
        * fz0p
        * (1.0 + p.ppy1 * dpi)
        * (1.0 - p.pky3 * gs.abs())
        * (p.pky4 * ((fz / fz0p) / ((p.pky2 + p.pky5 * gs * gs) * (1.0 + p.ppy2 * dpi))).atan())
            .sin()
        * p.lky;
    let kya_p = kya + EPS * sgn(kya);
    let svyg = fz * (p.pvy3 + p.pvy4 * dfz) * gs * p.lkyc * lmuy_p;
    let svy = fz * (p.pvy1 + p.pvy2 * dfz) * p.lvy * lmuy_p + svyg;
    let shy = (p.phy1 + p.phy2 * dfz) * p.lhy + (kyg0 * gs - svyg) / kya_p;
    let ay = alpha_s + shy;
    let cy = p.pcy1 * p.lcy;
    let muy = (p.pdy1 + p.pdy2 * dfz)
        * (1.0 + p.ppy3 * dpi + p.ppy4 * dpi * dpi)
        * (1.0 - p.pdy3 * gs * gs)
        * lmuy_s;
    let dy = muy * fz;
    let ey = ((p.pey1 + p.pey2 * dfz)
        * (1.0 + p.pey5 * gs * gs - (p.pey3 + p.pey4 * gs) * sgn(ay))
        * p.ley)
        .min(1.0);
    let by = kya / (cy * dy + EPS);
    let fy0 = sine_form(by, cy, dy, ey, ay) + svy;

    // Longitudinal, combined slip (4.E50–4.E57).
    let shxa = p.rhx1;
    let bxa = (p.rbx1 + p.rbx3 * gs * gs) * (p.rbx2 * kappa).atan().cos() * p.lxal;
    let cxa = p.rcx1;
    let exa = (p.rex1 + p.rex2 * dfz).min(1.0);
    let gxa0 = cosine_form(bxa, cxa, 1.0, exa, shxa);
    let gxa = cosine_form(bxa, cxa, 1.0, exa, alpha_s + shxa) / gxa0;
    let fx = gxa * fx0;

    // Lateral, combined slip (4.E58–4.E67).
    let shyk = p.rhy1 + p.rhy2 * dfz;
    let byk = (p.rby1 + p.rby4 * gs * gs) * (p.rby2 * (alpha_s - p.rby3)).atan().cos() * p.lyka;
    let cyk = p.rcy1;
    let eyk = (p.rey1 + p.rey2 * dfz).min(1.0);
    let gyk0 = cosine_form(byk, cyk, 1.0, eyk, shyk);
    let gyk = cosine_form(byk, cyk, 1.0, eyk, kappa + shyk) / gyk0;
    let dvyk = muy * fz * (p.rvy1 + p.rvy2 * dfz + p.rvy3 * gs) * (p.rvy4 * alpha_s).atan().cos();
    let svyk = dvyk * (p.rvy5 * (p.rvy6 * kappa).atan()).sin() * p.lvyka;
    let fy = gyk * fy0 + svyk;

    // Aligning moment, combined slip (4.E31–4.E49, 4.E71–4.E78).
    let sht = p.qhz1 + p.qhz2 * dfz + (p.qhz3 + p.qhz4 * dfz) * gs;
    let at = alpha_s + sht;
    let bt = (p.qbz1 + p.qbz2 * dfz + p.qbz3 * dfz * dfz)
        * (1.0 + p.qbz4 * gs + p.qbz5 * gs.abs())
        * p.lky
        / lmuy_s;
    let ct = p.qcz1;
    let dt0 = fz
        * (p.unloaded_radius / fz0p)
        * (p.qdz1 + p.qdz2 * dfz)
        * (1.0 - p.ppz1 * dpi)
        * p.ltr
        * s_vcx;
    let dt = dt0 * (1.0 + p.qdz3 * gs.abs() + p.qdz4 * gs * gs);
    let et = ((p.qez1 + p.qez2 * dfz + p.qez3 * dfz * dfz)
        * (1.0 + (p.qez4 + p.qez5 * gs) * (2.0 / std::f64::consts::PI) * (bt * ct * at).atan()))
    .min(1.0);
    let shf = shy + svy / kya_p;
    let ar = alpha_s + shf;
    let br = p.qbz9 * p.lky / lmuy_s + p.qbz10 * by * cy;
    let cr = 1.0;
    let dr = fz
        * p.unloaded_radius
        * ((p.qdz6 + p.qdz7 * dfz) * p.lres
            + ((p.qdz8 + p.qdz9 * dfz) * (1.0 + p.ppz2 * dpi)
                + (p.qdz10 + p.qdz11 * dfz) * gs.abs())
                * gs
                * p.lkzc)
        * lmuy_s
        * s_vcx
        * cos_a;
    let ratio = kxk / kya_p * kappa;
    let at_eq = (at * at + ratio * ratio).sqrt() * sgn(at);
    let ar_eq = (ar * ar + ratio * ratio).sqrt() * sgn(ar);
    let t = cosine_form(bt, ct, dt, et, at_eq) * cos_a;
    let mzr = dr * (cr * (br * ar_eq).atan()).cos();
    let fy_p = gyk * fy0;
    let s =
        p.unloaded_radius * (p.ssz1 + p.ssz2 * (fy / fz0p) + (p.ssz3 + p.ssz4 * dfz) * gs) * p.ls;
    let mz = -t * fy_p + mzr + s * fx;

    // Relaxation lengths (MF-Tyre's PTX and PTY forms).
    let sigma_kappa =
        fz * (p.ptx1 + p.ptx2 * dfz) * (-p.ptx3 * dfz).exp() * (p.unloaded_radius / fz0p) * p.lsgkp;
    let sigma_alpha = p.pty1
        * (2.0 * (fz / (p.pty2 * fz0p)).atan()).sin()
        * (1.0 - p.pky3 * gs.abs())
        * p.unloaded_radius
        * p.lfzo
        * p.lsgal;
    MfOutput {
        fx,
        fy,
        mz,
        fx0,
        fy0,
        kxk,
        kya,
        sigma_kappa,
        sigma_alpha,
    }
}

/// The slip stiffnesses Kxκ (N) and Kyα (N/rad) and the relaxation lengths σκ, σα (m) at
/// load `fz` and inclination `gamma` (rad): [`evaluate`]'s, without the forces.
pub fn stiffness(p: &Mf61, fz: f64, gamma: f64) -> (f64, f64, f64, f64) {
    if fz <= 0.0 || !fz.is_finite() {
        return (0.0, 0.0, 0.0, 0.0);
    }
    let fz0p = p.fnomin * p.lfzo;
    let dfz = fz / fz0p - 1.0;
    let dpi = p.inflpres / p.nompres - 1.0;
    let gs = gamma.sin();
    let kxk = fz
        * (p.pkx1 + p.pkx2 * dfz)
        * (p.pkx3 * dfz).exp()
        * (1.0 + p.ppx1 * dpi + p.ppx2 * dpi * dpi)
        * p.lkx;
    let kya = p.pky1
        * fz0p
        * (1.0 + p.ppy1 * dpi)
        * (1.0 - p.pky3 * gs.abs())
        * (p.pky4 * ((fz / fz0p) / ((p.pky2 + p.pky5 * gs * gs) * (1.0 + p.ppy2 * dpi))).atan())
            .sin()
        * p.lky;
    let sigma_kappa =
        fz * (p.ptx1 + p.ptx2 * dfz) * (-p.ptx3 * dfz).exp() * (p.unloaded_radius / fz0p) * p.lsgkp;
    let sigma_alpha = p.pty1
        * (2.0 * (fz / (p.pty2 * fz0p)).atan()).sin()
        * (1.0 - p.pky3 * gs.abs())
        * p.unloaded_radius
        * p.lfzo
        * p.lsgal;
    (kxk, kya, sigma_kappa, sigma_alpha)
}

/// The peak factors of the pure-slip curves, N: D_x = μ_x·F_z (longitudinal) and
/// D_y = μ_y·F_z (lateral), at load `fz` (N) and inclination `gamma` (rad), with the file's
/// friction scales λμx, λμy (a road's friction is in them: [`Mf61::on_road`]). Both are
/// magnitudes (≥ 0); the side the tyre is mounted on does not change them.
pub fn peaks(p: &Mf61, fz: f64, gamma: f64) -> (f64, f64) {
    if fz <= 0.0 || !fz.is_finite() {
        return (0.0, 0.0);
    }
    let fz0p = p.fnomin * p.lfzo;
    let dfz = fz / fz0p - 1.0;
    let dpi = p.inflpres / p.nompres - 1.0;
    let gs = gamma.sin();
    let mux = (p.pdx1 + p.pdx2 * dfz)
        * (1.0 + p.ppx3 * dpi + p.ppx4 * dpi * dpi)
        * (1.0 - p.pdx3 * gamma * gamma)
        * p.lmux;
    let muy = (p.pdy1 + p.pdy2 * dfz)
        * (1.0 + p.ppy3 * dpi + p.ppy4 * dpi * dpi)
        * (1.0 - p.pdy3 * gs * gs)
        * p.lmuy;
    ((mux * fz).abs(), (muy * fz).abs())
}

/// [`evaluate`] for a tyre mounted on the left (`left`) or right side of a car: a tyre
/// measured on the other side is mirrored (α, γ → −α, −γ in; Fy, Mz, Kyα's sign kept → −Fy,
/// −Mz out), so that a car with one `.tir` on all four wheels is mirror-symmetric.
pub fn evaluate_mounted(p: &Mf61, left: bool, inp: &MfInput) -> MfOutput {
    if left == p.measured_left {
        return evaluate(p, inp);
    }
    let m = MfInput {
        alpha: -inp.alpha,
        gamma: -inp.gamma,
        ..*inp
    };
    let o = evaluate(p, &m);
    MfOutput {
        fy: -o.fy,
        mz: -o.mz,
        fy0: -o.fy0,
        ..o
    }
}
