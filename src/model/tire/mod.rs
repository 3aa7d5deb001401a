//! Tyres in the road's plane: what a tyre's longitudinal and lateral forces and aligning moment
//! are made of, as data. Two laws: Pacejka's Magic Formula 6.1 read from a TNO `.tir` property
//! file ([`read_tir`]; the equations are evaluated in `plant::tire`), and a linear tyre
//! (cornering and longitudinal slip stiffness) for the comparison with the bicycle model.
//!
//! Axes and signs: TNO's / ISO 8855's W axis system at the contact point — x along the wheel's
//! heading in the road plane, y to its left in the road plane, z along the road's normal, up.
//! Longitudinal slip κ = −V_sx/|V_cx| (positive driving), slip angle α with
//! tan α = V_sy/|V_cx| (positive when the contact point slides to the left of the heading, so
//! that a tyre pushes right: the cornering stiffness of a `.tir` file is negative), inclination
//! γ positive when the wheel's top leans to the right (its left-pointing spin axis tilted up).

mod tir;

pub use tir::{parse_tir, read_tir, TIR_KEYS};

/// A tyre's law in the road's plane.
#[derive(Debug, Clone, PartialEq)]
pub enum TireModel {
    /// Pacejka's Magic Formula 6.1 (pure and combined slip, load and camber dependence,
    /// aligning moment, relaxation lengths), from a `.tir` file.
    MagicFormula(Box<Mf61>),
    /// A linear tyre: forces proportional to the slips (and to the load), saturated on a
    /// friction circle.
    Linear(LinearTire),
}

impl TireModel {
    /// The unloaded radius the law is normalised by, m (the linear tyre has none: `None`).
    pub fn unloaded_radius_m(&self) -> Option<f64> {
        match self {
            TireModel::MagicFormula(p) => Some(p.unloaded_radius),
            TireModel::Linear(_) => None,
        }
    }
}

/// The linear tyre: Fx = C_κ·κ′·Fz/Fz₀, Fy = −C_α·tan α′·Fz/Fz₀ (ISO W axes: a positive slip
/// angle pushes right), no aligning moment, the resultant capped at μ·Fz; κ′ and α′ the
/// relaxed slips (relaxation length σ, the same both ways).
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct LinearTire {
    /// Cornering stiffness at the nominal load, N/rad (positive).
    pub cornering_stiffness_n_per_rad: f64,
    /// Longitudinal slip stiffness at the nominal load, N per unit slip (positive).
    pub longitudinal_stiffness_n: f64,
    /// The load the stiffnesses are given at, N: forces scale with Fz/Fz₀.
    pub nominal_load_n: f64,
    /// Relaxation length, m (lateral and longitudinal).
    pub relaxation_length_m: f64,
    /// Friction coefficient of the circle that caps the resultant.
    pub friction: f64,
}

/// Magic Formula 6.1 coefficients (TNO's names, lower case), the dimensions and the
/// operating conditions they were fitted at. Keys a file may omit take the defaults of
/// [`TIR_KEYS`]: scaling factors 1, pressure terms 0 (inflation at its nominal value).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mf61 {
    /// Where it was read from (for messages).
    pub source: String,
    /// Measured on the left (`TYRESIDE = 'LEFT'`, the default) or the right: a tyre on the
    /// other side of the car is mirrored (α → −α, γ → −γ; Fy, Mz → −Fy, −Mz).
    pub measured_left: bool,
    /// Speed below which the carcass deflection is damped (`VXLOW`), m/s.
    pub vxlow: f64,
    pub unloaded_radius: f64,
    pub fnomin: f64,
    pub inflpres: f64,
    pub nompres: f64,
    pub lfzo: f64,
    pub lcx: f64,
    pub lmux: f64,
    pub lex: f64,
    pub lkx: f64,
    pub lhx: f64,
    pub lvx: f64,
    pub lxal: f64,
    pub lcy: f64,
    pub lmuy: f64,
    pub ley: f64,
    pub lky: f64,
    pub lkyc: f64,
    pub lkzc: f64,
    pub lhy: f64,
    pub lvy: f64,
    pub ltr: f64,
    pub lres: f64,
    pub lyka: f64,
    pub lvyka: f64,
    pub ls: f64,
    pub lsgkp: f64,
    pub lsgal: f64,
    pub pcx1: f64,
    pub pdx1: f64,
    pub pdx2: f64,
    pub pdx3: f64,
    pub pex1: f64,
    pub pex2: f64,
    pub pex3: f64,
    pub pex4: f64,
    pub pkx1: f64,
    pub pkx2: f64,
    pub pkx3: f64,
    pub phx1: f64,
    pub phx2: f64,
    pub pvx1: f64,
    pub pvx2: f64,
    pub rbx1: f64,
    pub rbx2: f64,
    pub rbx3: f64,
    pub rcx1: f64,
    pub rex1: f64,
    pub rex2: f64,
    pub rhx1: f64,
    pub ppx1: f64,
    pub ppx2: f64,
    pub ppx3: f64,
    pub ppx4: f64,
    pub ptx1: f64,
    pub ptx2: f64,
    pub ptx3: f64,
    pub pcy1: f64,
    pub pdy1: f64,
    pub pdy2: f64,
    pub pdy3: f64,
    pub pey1: f64,
    pub pey2: f64,
    pub pey3: f64,
    pub pey4: f64,
    pub pey5: f64,
    pub pky1: f64,
    pub pky2: f64,
    pub pky3: f64,
    pub pky4: f64,
    pub pky5: f64,
    pub pky6: f64,
    pub pky7: f64,
    pub phy1: f64,
    pub phy2: f64,
    pub pvy1: f64,
    pub pvy2: f64,
    pub pvy3: f64,
    pub pvy4: f64,
    pub rby1: f64,
    pub rby2: f64,
    pub rby3: f64,
    pub rby4: f64,
    pub rcy1: f64,
    pub rey1: f64,
    pub rey2: f64,
    pub rhy1: f64,
    pub rhy2: f64,
    pub rvy1: f64,
    pub rvy2: f64,
    pub rvy3: f64,
    pub rvy4: f64,
    pub rvy5: f64,
    pub rvy6: f64,
    pub ppy1: f64,
    pub ppy2: f64,
    pub ppy3: f64,
    pub ppy4: f64,
    pub ppy5: f64,
    pub pty1: f64,
    pub pty2: f64,
    pub qbz1: f64,
    pub qbz2: f64,
    pub qbz3: f64,
    pub qbz4: f64,
    pub qbz5: f64,
    pub qbz9: f64,
    pub qbz10: f64,
    pub qcz1: f64,
    pub qdz1: f64,
    pub qdz2: f64,
    pub qdz3: f64,
    pub qdz4: f64,
    pub qdz6: f64,
    pub qdz7: f64,
    pub qdz8: f64,
    pub qdz9: f64,
    pub qdz10: f64,
    pub qdz11: f64,
    pub qez1: f64,
    pub qez2: f64,
    pub qez3: f64,
    pub qez4: f64,
    pub qez5: f64,
    pub qhz1: f64,
    pub qhz2: f64,
    pub qhz3: f64,
    pub qhz4: f64,
    pub ssz1: f64,
    pub ssz2: f64,
    pub ssz3: f64,
    pub ssz4: f64,
    pub ppz1: f64,
    pub ppz2: f64,
}

impl Mf61 {
    /// A coefficient by its TNO name (upper case), for the reader.
    pub(crate) fn slot(&mut self, key: &str) -> Option<&mut f64> {
        macro_rules! slots {
            ($($name:literal => $field:ident),* $(,)?) => {
                match key {
                    $($name => Some(&mut self.$field),)*
                    _ => None,
                }
            };
        }
        slots!(
            "VXLOW" => vxlow, "UNLOADED_RADIUS" => unloaded_radius, "FNOMIN" => fnomin,
            "INFLPRES" => inflpres, "NOMPRES" => nompres,
            "LFZO" => lfzo, "LCX" => lcx, "LMUX" => lmux, "LEX" => lex, "LKX" => lkx,
            "LHX" => lhx, "LVX" => lvx, "LXAL" => lxal, "LCY" => lcy, "LMUY" => lmuy,
            "LEY" => ley, "LKY" => lky, "LKYC" => lkyc, "LKZC" => lkzc, "LHY" => lhy,
            "LVY" => lvy, "LTR" => ltr, "LRES" => lres, "LYKA" => lyka, "LVYKA" => lvyka,
            "LS" => ls, "LSGKP" => lsgkp, "LSGAL" => lsgal,
            "PCX1" => pcx1, "PDX1" => pdx1, "PDX2" => pdx2, "PDX3" => pdx3, "PEX1" => pex1,
            "PEX2" => pex2, "PEX3" => pex3, "PEX4" => pex4, "PKX1" => pkx1, "PKX2" => pkx2,
            "PKX3" => pkx3, "PHX1" => phx1, "PHX2" => phx2, "PVX1" => pvx1, "PVX2" => pvx2,
            "RBX1" => rbx1, "RBX2" => rbx2, "RBX3" => rbx3, "RCX1" => rcx1, "REX1" => rex1,
            "REX2" => rex2, "RHX1" => rhx1, "PPX1" => ppx1, "PPX2" => ppx2, "PPX3" => ppx3,
            "PPX4" => ppx4, "PTX1" => ptx1, "PTX2" => ptx2, "PTX3" => ptx3,
            "PCY1" => pcy1, "PDY1" => pdy1, "PDY2" => pdy2, "PDY3" => pdy3, "PEY1" => pey1,
            "PEY2" => pey2, "PEY3" => pey3, "PEY4" => pey4, "PEY5" => pey5, "PKY1" => pky1,
            "PKY2" => pky2, "PKY3" => pky3, "PKY4" => pky4, "PKY5" => pky5, "PKY6" => pky6,
            "PKY7" => pky7, "PHY1" => phy1, "PHY2" => phy2, "PVY1" => pvy1, "PVY2" => pvy2,
            "PVY3" => pvy3, "PVY4" => pvy4, "RBY1" => rby1, "RBY2" => rby2, "RBY3" => rby3,
            "RBY4" => rby4, "RCY1" => rcy1, "REY1" => rey1, "REY2" => rey2, "RHY1" => rhy1,
            "RHY2" => rhy2, "RVY1" => rvy1, "RVY2" => rvy2, "RVY3" => rvy3, "RVY4" => rvy4,
            "RVY5" => rvy5, "RVY6" => rvy6, "PPY1" => ppy1, "PPY2" => ppy2, "PPY3" => ppy3,
            "PPY4" => ppy4, "PPY5" => ppy5, "PTY1" => pty1, "PTY2" => pty2,
            "QBZ1" => qbz1, "QBZ2" => qbz2, "QBZ3" => qbz3, "QBZ4" => qbz4, "QBZ5" => qbz5,
            "QBZ9" => qbz9, "QBZ10" => qbz10, "QCZ1" => qcz1, "QDZ1" => qdz1, "QDZ2" => qdz2,
            "QDZ3" => qdz3, "QDZ4" => qdz4, "QDZ6" => qdz6, "QDZ7" => qdz7, "QDZ8" => qdz8,
            "QDZ9" => qdz9, "QDZ10" => qdz10, "QDZ11" => qdz11, "QEZ1" => qez1,
            "QEZ2" => qez2, "QEZ3" => qez3, "QEZ4" => qez4, "QEZ5" => qez5, "QHZ1" => qhz1,
            "QHZ2" => qhz2, "QHZ3" => qhz3, "QHZ4" => qhz4, "SSZ1" => ssz1, "SSZ2" => ssz2,
            "SSZ3" => ssz3, "SSZ4" => ssz4, "PPZ1" => ppz1, "PPZ2" => ppz2,
        )
    }

    /// The same tyre on a road whose friction is `mu` times the one it was measured on: the
    /// friction scales λμx and λμy multiplied by `mu` (0: no grip at all).
    pub fn on_road(&self, mu: f64) -> Mf61 {
        let mut p = self.clone();
        p.lmux *= mu;
        p.lmuy *= mu;
        p
    }
}
