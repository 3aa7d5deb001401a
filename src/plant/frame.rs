//! What a 3D view needs of a plant: its links, force lines, linkage points and construction
//! lines at one instant. Drawing is not physics: a plant with geometry also implements
//! [`Draw3d`], and [`Plant`](super::Plant) knows nothing of it.

/// A plant that can say where its parts are, for a viewer.
pub trait Draw3d {
    /// The 3D state now (world frame, m, N).
    fn frame3d(&self) -> Frame3d;
}

/// A plant that can also be drawn.
pub trait DrawnPlant: super::Plant + Draw3d {}
impl<T: super::Plant + Draw3d> DrawnPlant for T {}

/// What a 3D view needs of a plant at one instant (world frame, m, N).
#[derive(Debug, Clone, Default)]
pub struct Frame3d {
    /// Every moving link: name, translation and rotation quaternion (x, y, z, w).
    pub links: Vec<(String, [f64; 3], [f64; 4])>,
    /// Force lines: name, the two ends and the force along them (N, compression positive).
    pub lines: Vec<(String, [f64; 3], [f64; 3], f64)>,
    /// What each line is (in the order of `lines`), for drawing it as what it is.
    pub line_kinds: Vec<LineKind>,
    /// The linkage's points now, for drawing the arms from their hardpoints.
    pub linkage: Option<LinkagePoints>,
    /// The tyre's contact patch: centre, length along the road and width, m.
    pub patch: Option<([f64; 3], f64, f64)>,
    /// Tyre contact point and the force on the tyre there.
    pub contact: Option<([f64; 3], [f64; 3])>,
    /// Road (post) height under the wheel, m, and the wheel centre (x, y).
    pub road: Option<(f64, [f64; 2])>,
    /// Whether the tyre drives on the road as a surface (no post under it).
    pub on_surface: bool,
    /// The suspension's construction lines now (instant and roll centres, kingpin axis),
    /// when the mechanism has the hardpoints for them.
    pub construction: Option<crate::kinematics::linkage::Construction>,
    /// Values to show beside the view: a readable name with its unit, and the value.
    pub readout: Vec<(String, f64)>,
    /// A car's corners, each with its own linkage, construction lines, tyre and road (drawn
    /// under `<name>/`), by name (`fl` …).
    pub corners: Vec<(String, Frame3d)>,
    /// A car body's attitude now, for drawing it with its roll and pitch exaggerated.
    pub body: Option<BodyAttitude>,
    /// Each bushing: its name and its centre as the first link carries it and as the second
    /// does (world, m); they part by the bushing's deflection.
    pub bushings: Vec<(String, [f64; 3], [f64; 3])>,
}

/// A car body's attitude: where its centre of gravity stood at the start (world, m), heave
/// (m, up +), pitch (rad, nose down +) and roll (rad, left up +) since, and its box: centre
/// from the centre of gravity and half sizes (m, along the body's X, Y, Z).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct BodyAttitude {
    pub cg0: [f64; 3],
    pub heave_m: f64,
    pub pitch_rad: f64,
    pub roll_rad: f64,
    pub offset_m: [f64; 3],
    pub half_m: [f64; 3],
}

/// What a force line of a 3D frame is.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum LineKind {
    /// A spring (drawn as a coil), with its static force (N) for the colour scale.
    Spring { static_n: f64 },
    /// A damper (body and rod), with its design length (m).
    Damper { design_m: f64 },
    /// A stop, whether engaged now; `bump` for a bump stop.
    Stop { bump: bool, engaged: bool },
    /// A coilover: spring and damper on one line.
    Coilover { static_n: f64, design_m: f64 },
    /// Anything else (a link drawn between two joints, an actuator).
    #[default]
    Plain,
}

/// The double wishbone's points at one instant, world frame, m.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LinkagePoints {
    pub lca_f: [f64; 3],
    pub lca_b: [f64; 3],
    pub lca_u: [f64; 3],
    pub uca_f: [f64; 3],
    pub uca_b: [f64; 3],
    pub uca_u: [f64; 3],
    pub tierod_c: [f64; 3],
    pub tierod_u: [f64; 3],
    pub spindle: [f64; 3],
}

/// A double wishbone's hardpoints for drawing its arms and construction lines: each design
/// point (the mechanism's frame) with the link that carries it.
#[derive(Debug, Clone)]
pub(crate) struct CornerDrawing {
    chassis: usize,
    upright: usize,
    /// The tie rod's link, else the upright.
    tie: usize,
    /// Lower front, lower back, upper front, upper back pivots (on the chassis).
    pivots: [nalgebra::Vector3<f64>; 4],
    /// The arms' outer ball joints (on the upright).
    lca_u: nalgebra::Vector3<f64>,
    uca_u: nalgebra::Vector3<f64>,
    /// The tie rod's inner and outer ends (on the tie rod).
    tierod: [nalgebra::Vector3<f64>; 2],
}

impl CornerDrawing {
    /// From a corner's geometry and roles, its points placed by `place` and its links mapped
    /// by `link` (both the identity for the corner on its own).
    pub(crate) fn of(
        g: &crate::kinematics::linkage::Geometry,
        roles: &crate::kinematics::linkage::Roles,
        place: impl Fn(&nalgebra::Vector3<f64>) -> nalgebra::Vector3<f64>,
        link: impl Fn(usize) -> Result<usize, String>,
    ) -> Result<Self, String> {
        let upright = link(roles.upright)?;
        Ok(CornerDrawing {
            chassis: link(roles.chassis)?,
            upright,
            tie: roles.tie_rod.map(&link).transpose()?.unwrap_or(upright),
            pivots: [g.lca_f, g.lca_b, g.uca_f, g.uca_b].map(|p| place(&p)),
            lca_u: place(&g.lca_u),
            uca_u: place(&g.uca_u),
            tierod: [place(&g.tierod_c), place(&g.tierod_u)],
        })
    }

    /// The arms' points and the construction lines now, each design point carried by its
    /// link's motion (`moved`, world), the wheel centred at `spindle` on `axis` (radius m).
    pub(crate) fn draw(
        &self,
        moved: impl Fn(usize, &nalgebra::Vector3<f64>) -> nalgebra::Vector3<f64>,
        spindle: &nalgebra::Vector3<f64>,
        axis: &nalgebra::Vector3<f64>,
        radius: f64,
    ) -> (LinkagePoints, crate::kinematics::linkage::Construction) {
        let pivots = self.pivots.map(|p| moved(self.chassis, &p));
        let (lca_u, uca_u) = (
            moved(self.upright, &self.lca_u),
            moved(self.upright, &self.uca_u),
        );
        let a3 = |v: nalgebra::Vector3<f64>| [v.x, v.y, v.z];
        let points = LinkagePoints {
            lca_f: a3(pivots[0]),
            lca_b: a3(pivots[1]),
            lca_u: a3(lca_u),
            uca_f: a3(pivots[2]),
            uca_b: a3(pivots[3]),
            uca_u: a3(uca_u),
            tierod_c: a3(moved(self.tie, &self.tierod[0])),
            tierod_u: a3(moved(self.tie, &self.tierod[1])),
            spindle: a3(*spindle),
        };
        let construction = crate::kinematics::linkage::Construction::of(
            pivots, &lca_u, &uca_u, spindle, axis, radius,
        );
        (points, construction)
    }
}
