//! The viewer layout a recording opens on, written as rerun blueprint entities (the SDK's
//! builder in 0.36 cannot set a 3D view's eye from Rust, so the layout is logged here the way
//! the builder does, with `EyeControls3D` beside each 3D view):
//!
//! - left: the corner from the front three-quarter, over a row of front, side and top views
//!   framed on the first case's wheel (orbital eyes: the user can still orbit), and the
//!   readout following the timeline;
//! - right: body acceleration, suspension deflection, tyre force and camber (a kinematics
//!   sweep's own curves against travel instead);
//!
//! for a whole car the views stand back to frame all of it, and the plots are its vertical
//! acceleration, pitch, roll and the front-left corner's deflection and tyre force (a 7-DOF's
//! beside them in `compare`).

use rerun::external::re_log_types::{BlueprintActivationCommand, LogMsg, RecordingId};
use rerun::external::re_sdk_types::blueprint::archetypes as bp;
use rerun::external::re_sdk_types::blueprint::components as bc;
use rerun::RecordingStream;

use crate::error::{Error, Result};

fn err(e: impl std::fmt::Display) -> Error {
    Error::usage(format!("rerun blueprint: {e}"))
}

/// The factor on a car's roll and pitch in its attitude view (`attitude/<case>`).
pub const ATTITUDE_GAIN: f64 = 20.0;

/// Where the 3D views look: the wheel centre of the first case and that case's entity root;
/// for a whole car, its centre of gravity instead (the views stand back to see all of it).
#[derive(Debug, Clone)]
pub struct Framing {
    pub wheel: [f64; 3],
    pub case: String,
    pub car: Option<[f64; 3]>,
    /// The plots on the right as (title, the entities under `plots/` it shows), when not a
    /// simulation's (a kinematics sweep plots its curves against travel).
    pub plots: Vec<(String, Vec<String>)>,
    /// Entities hidden in the 3D views until the user turns them on (the eye in the
    /// blueprint panel): the URDF's own shapes of links drawn from their hardpoints.
    pub hidden: Vec<String>,
    /// A comparison: a plot of each case's difference (multibody − lumped) and the NRMSE
    /// table beside the plots.
    pub compare: bool,
    /// A car that handles (tyres in the road's plane): its layout is the top view following
    /// the car (`top/<case>/`, see `output::rerun::handling`) over its front three-quarter
    /// view (following it too; no attitude view, which stays at the start), and the handling
    /// plots: steering-wheel angle, road-wheel steer, yaw rate, lateral acceleration, sideslip
    /// and the slip angles.
    pub handling: bool,
}

/// The cameras framed on a car whose chassis's centre of gravity is at `c`: front
/// three-quarter, front (along −X), side (along −Y from the left), and its attitude view's
/// (from the front left, above: `attitude/<case>`, in place of a top view).
pub fn car_eyes(c: [f64; 3]) -> [(&'static str, Eye); 4] {
    let c = [c[0] as f32, c[1] as f32, c[2] as f32];
    let up = [0.0, 0.0, 1.0];
    let low = [c[0], c[1], 0.45 * c[2]];
    [
        (
            "car, front three-quarter",
            Eye {
                position: [c[0] + 2.9, c[1] - 2.6, c[2] + 1.0],
                target: low,
                up,
            },
        ),
        (
            "front",
            Eye {
                position: [c[0] + 4.2, c[1], low[2]],
                target: low,
                up,
            },
        ),
        (
            "side",
            Eye {
                position: [c[0], c[1] + 4.4, low[2]],
                target: low,
                up,
            },
        ),
        (
            "attitude",
            Eye {
                position: [c[0] + 4.0, c[1] + 3.5, c[2] + 0.7],
                target: [c[0], c[1], 0.6 * c[2]],
                up,
            },
        ),
    ]
}

/// The top view's camera over a car whose centre of gravity is at `c` (m): 9 m above it (the
/// distance rerun's tracking eye takes to `output::rerun::handling::follow_top`'s points),
/// looking down the road's normal, the car's start heading (+X) to the right of the screen
/// and its left (+Y) up: the car's length along the view's long side.
pub fn top_eye(c: [f64; 3]) -> Eye {
    let c = [c[0] as f32, c[1] as f32];
    Eye {
        position: [c[0], c[1], 9.0],
        target: [c[0], c[1], 0.0],
        up: [0.0, 1.0, 0.0],
    }
}

/// A camera of the layout: eye position and look target (world, m), up +Z unless given.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Eye {
    pub position: [f32; 3],
    pub target: [f32; 3],
    pub up: [f32; 3],
}

/// The four cameras framed on a wheel centre `c`: front three-quarter (ahead, inboard and
/// above, so the linkage stands in front of its tyre), front (along −X: camber, instant and roll centres), side (along −Y from outboard:
/// caster, anti-dive) and top (down: toe). The front view looks halfway to the centreline so
/// the roll centre on y = 0 is in the picture.
pub fn eyes(c: [f64; 3]) -> [(&'static str, Eye); 4] {
    let c = [c[0] as f32, c[1] as f32, c[2] as f32];
    let up = [0.0, 0.0, 1.0];
    [
        (
            "corner, front three-quarter",
            Eye {
                position: [c[0] + 0.95, c[1] - 0.95, c[2] + 0.5],
                target: [c[0], c[1] - 0.2, c[2] - 0.05],
                up,
            },
        ),
        (
            "front",
            Eye {
                position: [c[0] + 1.8, c[1] * 0.5, c[2]],
                target: [c[0], c[1] * 0.5, c[2]],
                up,
            },
        ),
        (
            "side",
            Eye {
                position: [c[0], c[1] + 1.8, c[2]],
                target: [c[0], c[1], c[2]],
                up,
            },
        ),
        (
            "top",
            Eye {
                position: [c[0], c[1] - 0.2, c[2] + 1.8],
                target: [c[0], c[1] - 0.2, c[2]],
                up: [1.0, 0.0, 0.0],
            },
        ),
    ]
}

struct Writer {
    rec: RecordingStream,
}

impl Writer {
    fn id() -> String {
        uuid::Uuid::new_v4().to_string()
    }

    fn view(
        &self,
        class: &str,
        name: &str,
        origin: &str,
        contents: &str,
        eye: Option<Eye>,
    ) -> Result<String> {
        let path = format!("view/{}", Self::id());
        self.rec
            .log(
                format!("{path}/ViewContents"),
                // One query expression per line.
                &bp::ViewContents::new(
                    contents
                        .lines()
                        .map(|l| bc::QueryExpression(l.to_string().into())),
                ),
            )
            .map_err(err)?;
        self.rec
            .log(
                path.as_str(),
                &bp::ViewBlueprint::new(bc::ViewClass(class.to_string().into()))
                    .with_display_name(name)
                    .with_space_origin(origin),
            )
            .map_err(err)?;
        if class == "TimeSeries" {
            // The legend top right: where a run's signals have settled by its end.
            self.rec
                .log(
                    format!("{path}/PlotLegend"),
                    &bp::PlotLegend::new().with_corner(bc::Corner2D::RightTop),
                )
                .map_err(err)?;
        }
        if let Some(e) = eye {
            self.rec
                .log(
                    format!("{path}/EyeControls3D"),
                    &bp::EyeControls3D::new()
                        .with_kind(bc::Eye3DKind::Orbital)
                        .with_position(e.position)
                        .with_look_target(e.target)
                        .with_eye_up(e.up),
                )
                .map_err(err)?;
        }
        Ok(path)
    }

    /// Make `view`'s eye follow `entity` (its `EyeControls3D` tracking entity).
    fn track(&self, view: &str, entity: &str) -> Result<()> {
        self.rec
            .log(
                format!("{view}/EyeControls3D"),
                &bp::EyeControls3D::new().with_tracking_entity(entity),
            )
            .map_err(err)
    }

    /// Hide `entities` in `view` until the user turns them on (rerun's `EntityBehavior`
    /// override, where the SDK's builder logs it).
    fn hide(&self, view: &str, entities: &[String]) -> Result<()> {
        for e in entities {
            self.rec
                .log(
                    format!("{view}/ViewContents/overrides/{e}/visualizers"),
                    &bp::EntityBehavior::new().with_visible(false),
                )
                .map_err(err)?;
        }
        Ok(())
    }

    /// Show `entities`' labels only on hover in `view` (a per-view override of the entity's
    /// `visualizer` — `Points3D` or `Boxes3D` — as the SDK's builder logs one), so the front
    /// view's centres and the ghosts do not label the tyre in the side and top views.
    fn labels_on_hover(&self, view: &str, entities: &[(String, &str)]) -> Result<()> {
        for (e, visualizer) in entities {
            let base = format!("{view}/ViewContents/overrides/{e}/visualizers");
            let id = uuid::Uuid::new_v4();
            let at = format!("{base}/{id}");
            self.rec
                .log(
                    at.as_str(),
                    &bp::VisualizerInstruction::new(bc::VisualizerType(
                        visualizer.to_string().into(),
                    )),
                )
                .map_err(err)?;
            let off: &dyn rerun::AsComponents = match *visualizer {
                "Boxes3D" => &rerun::Boxes3D::update_fields().with_show_labels(false),
                _ => &rerun::Points3D::update_fields().with_show_labels(false),
            };
            self.rec.log(at.as_str(), off).map_err(err)?;
            self.rec
                .log(
                    base,
                    &bp::ActiveVisualizers::new([bc::VisualizerInstructionId(id.into())]),
                )
                .map_err(err)?;
        }
        Ok(())
    }

    fn container(
        &self,
        kind: bc::ContainerKind,
        contents: &[String],
        shares: &[f32],
    ) -> Result<String> {
        let path = format!("container/{}", Self::id());
        let mut arch = bp::ContainerBlueprint::new(kind).with_contents(
            contents
                .iter()
                .map(|c| bc::IncludedContent(c.clone().into())),
        );
        if !shares.is_empty() {
            arch = match kind {
                bc::ContainerKind::Horizontal => arch.with_col_shares(shares.iter().copied()),
                _ => arch.with_row_shares(shares.iter().copied()),
            };
        }
        self.rec.log(path.as_str(), &arch).map_err(err)?;
        Ok(path)
    }
}

/// Send the layout to `rec` (framed on `framing` when there is a mechanism to look at, else
/// the plots and a 3D view on the viewer's own camera), active at once.
pub fn send(rec: &RecordingStream, app: &'static str, framing: Option<&Framing>) -> Result<()> {
    let (bp_rec, storage) = rerun::RecordingStreamBuilder::new(app)
        .recording_id(RecordingId::random())
        .blueprint()
        .memory()
        .map_err(err)?;
    bp_rec.set_time_sequence("blueprint", 0);
    let w = Writer { rec: bp_rec };
    // A plot of the entity `plots/<entity>` (a series per case and model).
    let plot_at = |name: &str, entity: &str| {
        w.view(
            "TimeSeries",
            name,
            &format!("plots/{entity}"),
            "$origin/**",
            None,
        )
    };
    // A signal's plot, titled with its shown unit (mm, deg, kN: `output::units`).
    let plot = |name: &str, sig: &str| {
        let axis = crate::output::units::axis_of(sig);
        plot_at(&format!("{name} ({})", axis.unit), &axis.key)
    };
    // A panel of several signals in one shown unit (each a line per case and model).
    let plot_of = |name: &str, sigs: &[&str]| {
        let contents: Vec<String> = sigs
            .iter()
            .map(|s| format!("+ $origin/{}/**", crate::output::units::axis_of(s).key))
            .collect();
        let unit = crate::output::units::axis_of(sigs[0]).unit;
        w.view(
            "TimeSeries",
            &format!("{name} ({unit})"),
            "plots",
            &contents.join("\n"),
            None,
        )
    };
    let car = framing.and_then(|f| f.car);
    let handling = framing.is_some_and(|f| f.handling);
    let own = framing.map(|f| f.plots.as_slice()).unwrap_or_default();
    let plots = if !own.is_empty() {
        own.iter()
            .map(|(title, entities)| match entities.as_slice() {
                [one] => plot_at(title, one),
                many => {
                    let contents: Vec<String> =
                        many.iter().map(|e| format!("+ $origin/{e}/**")).collect();
                    w.view("TimeSeries", title, "plots", &contents.join("\n"), None)
                }
            })
            .collect::<Result<Vec<_>>>()?
    } else if car.is_some() && handling {
        // A car that handles: its driver's input and its response, each case in its colour,
        // its corners' slip angles in the case's shades.
        vec![
            plot("steering-wheel angle, left +", "steer_wheel_deg")?,
            plot("road-wheel steer, left +", "steer_deg")?,
            plot("yaw rate, left +", "yaw_rate_radps")?,
            plot("lateral acceleration, left +", "lat_accel_mps2")?,
            plot("sideslip, left +", "sideslip_rad")?,
            plot_of(
                "slip angles, FL FR RL RR",
                &[
                    "fl_slip_angle_deg",
                    "fr_slip_angle_deg",
                    "rl_slip_angle_deg",
                    "rr_slip_angle_deg",
                ],
            )?,
        ]
    } else if car.is_some() {
        // The car's signals beside the 7-DOF's of the same quantity.
        vec![
            plot_of("vertical acceleration", &["cg_az_mps2", "body_az_mps2"])?,
            plot_of("pitch, nose down +", &["pitch_rad"])?,
            plot_of("roll, left up +", &["roll_rad"])?,
            plot_of(
                "suspension deflection, FL FR RL RR",
                &[
                    "fl_susp_defl_m",
                    "fr_susp_defl_m",
                    "rl_susp_defl_m",
                    "rr_susp_defl_m",
                ],
            )?,
            plot_of(
                "tyre force, FL FR RL RR",
                &[
                    "fl_tire_force_n",
                    "fr_tire_force_n",
                    "rl_tire_force_n",
                    "rr_tire_force_n",
                ],
            )?,
        ]
    } else {
        vec![
            plot("body acceleration", "body_az_mps2")?,
            plot("suspension deflection", "susp_defl_m")?,
            plot("tyre force", "tire_force_n")?,
            plot("camber", "camber_deg")?,
        ]
    };
    let mut plots = plots;
    let compare = framing.is_some_and(|f| f.compare);
    if compare {
        plots.push(plot_at(
            &format!(
                "{}, multibody − lumped (m/s²)",
                if car.is_some() {
                    "vertical acceleration"
                } else {
                    "body acceleration"
                }
            ),
            "difference",
        )?);
    }
    let right = w.container(bc::ContainerKind::Vertical, &plots, &[])?;
    let left = match framing {
        Some(f) => {
            let [main, rest @ ..] = match f.car {
                Some(c) => car_eyes(c),
                None => eyes(f.wheel),
            };
            let main = w.view("3D", main.0, "world", "$origin/**", Some(main.1))?;
            let top = match (f.handling, f.car) {
                (true, Some(c)) => {
                    // The car that handles leaves its start: its three-quarter view and the top
                    // view (every case's) follow it, each by the box it tracks (rerun frames a
                    // tracked entity by its bounds: `output::rerun::handling`).
                    w.track(&main, &crate::output::rerun::handling::follow_3d(&f.case))?;
                    let top = w.view(
                        "3D",
                        &format!(
                            "top view, following {} (forces {} m/kN)",
                            f.case,
                            crate::output::rerun::handling::FORCE_SCALE_M_PER_N * 1e3
                        ),
                        "top",
                        "$origin/**",
                        Some(top_eye(c)),
                    )?;
                    w.track(&top, &crate::output::rerun::handling::follow_top(&f.case))?;
                    Some(top)
                }
                _ => None,
            };
            let one_case = format!("$origin/{}/**", f.case);
            // A car's last camera is its attitude view's, the others look at the world.
            let world = match (&top, f.car) {
                (Some(_), _) => &rest[..0],
                (None, Some(_)) => &rest[..2],
                (None, None) => &rest[..],
            };
            let mut row: Vec<String> = world
                .iter()
                .map(|(name, eye)| w.view("3D", name, "world", &one_case, Some(*eye)))
                .collect::<Result<_>>()?;
            for v in std::iter::once(&main).chain(&row) {
                w.hide(v, &f.hidden)?;
            }
            // In the side and top views (the first case), labels on hover: the front view's
            // centres, a car's per corner, and the ghosts.
            let corners: Vec<String> = match f.car {
                Some(_) => crate::model::car::CORNERS
                    .iter()
                    .map(|c| format!("world/{}/{c}", f.case))
                    .collect(),
                None => vec![format!("world/{}", f.case)],
            };
            let mut quiet: Vec<(String, &str)> = corners
                .iter()
                .flat_map(|c| {
                    ["instant_centre", "roll_centre"]
                        .map(|p| (format!("{c}/construction/{p}"), "Points3D"))
                })
                .collect();
            for g in ["ghost_2dof/body", "ghost_2dof/wheel", "ghost_7dof/body"] {
                quiet.push((format!("world/{}/{g}", f.case), "Boxes3D"));
            }
            for v in row.iter().skip(1) {
                w.labels_on_hover(v, &quiet)?;
            }
            // The car's body with its roll and pitch exaggerated (not for a car that handles:
            // that view draws the body over its contact patches about its start, which a
            // car driving away leaves).
            if f.car.is_some() && top.is_none() {
                row.push(w.view(
                    "3D",
                    &format!("roll and pitch ×{ATTITUDE_GAIN:.0}"),
                    "attitude",
                    &one_case,
                    Some(rest[2].1),
                )?);
            }
            let row = match top {
                Some(_) => None,
                None => Some(w.container(bc::ContainerKind::Horizontal, &row, &[])?),
            };
            // A text view shows one document: the first case's readout.
            let readout = w.view(
                "TextDocument",
                "readout",
                &format!("readout/{}", f.case),
                "$origin",
                None,
            )?;
            let text = if f.compare {
                let nrmse = w.view(
                    "TextDocument",
                    "multibody against lumped",
                    "readout/nrmse",
                    "$origin",
                    None,
                )?;
                w.container(bc::ContainerKind::Horizontal, &[readout, nrmse], &[])?
            } else {
                readout
            };
            match (top, row) {
                // The top view over the three-quarter view.
                (Some(top), _) => w.container(
                    bc::ContainerKind::Vertical,
                    &[top, main, text],
                    &[4.0, 2.0, 0.6],
                )?,
                (None, row) => w.container(
                    bc::ContainerKind::Vertical,
                    &[main, row.unwrap_or_default(), text],
                    &[3.0, 2.0, 1.0],
                )?,
            }
        }
        None => {
            let main = w.view("3D", "corner", "world", "$origin/**", None)?;
            w.container(bc::ContainerKind::Vertical, &[main], &[])?
        }
    };
    let root = w.container(bc::ContainerKind::Horizontal, &[left, right], &[3.0, 2.0])?;
    // The blueprint and selection panels collapsed, the time panel to its controls: the views
    // get the screen (a click opens a panel again).
    for panel in ["blueprint_panel", "selection_panel"] {
        w.rec
            .log(
                panel,
                &bp::PanelBlueprint::new().with_state(bc::PanelState::Collapsed),
            )
            .map_err(err)?;
    }
    w.rec
        .log(
            "time_panel",
            &bp::TimePanelBlueprint::new().with_state(bc::PanelState::Collapsed),
        )
        .map_err(err)?;
    let root_id: uuid::Uuid = root.trim_start_matches("container/").parse().map_err(err)?;
    w.rec
        .log(
            "viewport",
            &bp::ViewportBlueprint::new()
                .with_root_container(bc::RootContainer(root_id.into()))
                .with_auto_layout(false)
                .with_auto_views(false),
        )
        .map_err(err)?;
    w.rec.flush_blocking().map_err(err)?;
    let msgs: Vec<LogMsg> = storage.take();
    let blueprint_id = msgs
        .iter()
        .find_map(|m| match m {
            LogMsg::SetStoreInfo(info) => Some(info.info.store_id.clone()),
            _ => None,
        })
        .ok_or_else(|| err("no store info in the blueprint"))?;
    rec.send_blueprint(
        msgs,
        BlueprintActivationCommand {
            blueprint_id,
            make_active: true,
            make_default: true,
        },
    );
    Ok(())
}
