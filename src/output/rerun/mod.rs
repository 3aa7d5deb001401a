//! Rerun recordings: the mechanism's links with their URDF visuals moving on `sim_time`,
//! the coilover and loop links as lines, the tyre's contact and force, the post, the
//! hardpoints, every signal under `plots/`, the 2-DOF as ghost boxes in `compare`, and the
//! kinematics sweep on a `travel_mm` timeline. ISO 8855 view coordinates (X forward, Y left,
//! Z up). The .rrd footer is written when the sink is dropped, on success or error.

use std::path::{Path, PathBuf};

use rerun::{RecordingStream, RecordingStreamBuilder};

use crate::error::{Error, Result};
use crate::model::mechanism::{Mechanism, VisualShape};
use crate::plant::Frame3d;
use crate::record::Record;

/// Where a recording goes.
#[derive(Debug, Clone, PartialEq)]
pub enum Target {
    /// Save to an .rrd file.
    Save(PathBuf),
    /// Start a viewer (the `rerun` binary of the same version on PATH).
    Spawn,
    /// Stream to a running viewer at this URL (`rerun+http://127.0.0.1:9876/proxy` by default).
    Connect(String),
}

/// Distance between the cases of a scene in the 3D view, m (each further back along X).
pub const CASE_SPACING_M: f32 = 1.5;

/// Rate at which 3D frames are logged, s.
pub const VISUAL_DT: f64 = 0.01;

/// An open recording.
pub struct Sink {
    rec: RecordingStream,
    /// Whether the layout has been sent (framed on the first mechanism logged, or at the end).
    layout_sent: std::sync::atomic::AtomicBool,
    /// Static rows already logged (styles, series names), so batches log them once.
    statics: std::sync::Mutex<std::collections::HashSet<String>>,
    /// Each case's recent wheel-centre positions, for its path across live batches.
    paths: std::sync::Mutex<std::collections::HashMap<String, Path3>>,
    /// Each case's place in its scene, for its colour (`output::palette`, as in the PNGs).
    case_order: std::sync::Mutex<std::collections::HashMap<String, usize>>,
}

/// A wheel path: its last points and how many it has seen.
#[derive(Default)]
struct Path3 {
    points: std::collections::VecDeque<[f32; 3]>,
    count_seen: usize,
}

impl std::ops::Deref for Path3 {
    type Target = std::collections::VecDeque<[f32; 3]>;
    fn deref(&self) -> &Self::Target {
        &self.points
    }
}

impl std::ops::DerefMut for Path3 {
    fn deref_mut(&mut self) -> &mut Self::Target {
        &mut self.points
    }
}

fn f3(v: [f64; 3]) -> [f32; 3] {
    [v[0] as f32, v[1] as f32, v[2] as f32]
}

fn err(e: impl std::fmt::Display) -> Error {
    Error::usage(format!("rerun: {e}"))
}

/// A rotation quaternion (x, y, z, w) from URDF roll-pitch-yaw.
fn quat_rpy(rot: &nalgebra::Rotation3<f64>) -> rerun::Quaternion {
    let q = nalgebra::UnitQuaternion::from_rotation_matrix(rot);
    rerun::Quaternion::from_xyzw([q.i as f32, q.j as f32, q.k as f32, q.w as f32])
}

/// Whether a spawned viewer can open its window: on Linux it needs DISPLAY or
/// WAYLAND_DISPLAY (checked before a run, so a long run does not end in this error).
pub fn can_spawn() -> Result<()> {
    if cfg!(target_os = "linux")
        && ["DISPLAY", "WAYLAND_DISPLAY"]
            .iter()
            .all(|k| std::env::var_os(k).is_none_or(|v| v.is_empty()))
    {
        return Err(err("--spawn: the viewer needs a display and neither DISPLAY nor WAYLAND_DISPLAY is set; write --rrd FILE and open it where there is one, or --connect to a running viewer"));
    }
    Ok(())
}

impl Sink {
    /// Open a recording. A `Spawn` needs the rerun binary; a `Connect` a listening viewer.
    pub fn open(app: &str, target: &Target) -> Result<Sink> {
        let _ = app;
        let b = RecordingStreamBuilder::new("wishbone");
        let rec = match target {
            Target::Save(p) => match super::dest(p)? {
                super::Dest::Stdout => b.stdout().map_err(|e| Error::output(p, e))?,
                _ => {
                    super::check_writable(p)?;
                    b.save(p).map_err(|e| Error::output(p, e))?
                }
            },
            Target::Spawn => {
                let ok = std::process::Command::new("rerun")
                    .arg("--version")
                    .output();
                match ok {
                    Ok(o) => {
                        let v = String::from_utf8_lossy(&o.stdout).to_string();
                        if !v.contains(" 0.36.") {
                            return Err(err(format!(
                                "--spawn needs the rerun viewer 0.36 on PATH, found '{}' (pip install \"rerun-sdk==0.36.*\")",
                                v.lines().next().unwrap_or("").trim()
                            )));
                        }
                    }
                    Err(_) => {
                        return Err(err("--spawn needs the rerun viewer on PATH: pip install \"rerun-sdk==0.36.*\""));
                    }
                }
                can_spawn()?;
                let rec = b.spawn().map_err(err)?;
                // The viewer serves on its port once its window is up; one that dies (no GPU, a
                // display it cannot open) never binds, and the stream would wait for it forever.
                let addr = std::net::SocketAddr::from(([127, 0, 0, 1], 9876));
                let deadline = std::time::Instant::now() + std::time::Duration::from_secs(15);
                while std::net::TcpStream::connect_timeout(
                    &addr,
                    std::time::Duration::from_millis(500),
                )
                .is_err()
                {
                    if std::time::Instant::now() > deadline {
                        return Err(err(format!("--spawn: the rerun viewer did not start listening on {addr} within 15 s (run `rerun` alone to see why); write --rrd FILE instead")));
                    }
                    std::thread::sleep(std::time::Duration::from_millis(200));
                }
                rec
            }
            Target::Connect(url) => {
                // Fail fast with a clear line when nothing listens there.
                let hostport = url
                    .split("://")
                    .nth(1)
                    .unwrap_or(url)
                    .split('/')
                    .next()
                    .unwrap_or("127.0.0.1:9876");
                let addr: std::net::SocketAddr = hostport.parse().map_err(|_| {
                    err(format!(
                        "--connect {url}: expected rerun+http://HOST:PORT/proxy"
                    ))
                })?;
                if std::net::TcpStream::connect_timeout(
                    &addr,
                    std::time::Duration::from_millis(500),
                )
                .is_err()
                {
                    return Err(err(format!("--connect {url}: no viewer is listening at {addr} (start one with `rerun`)")));
                }
                b.connect_grpc_opts(url.clone()).map_err(err)?
            }
        };
        rec.log_static("world", &rerun::ViewCoordinates::FLU())
            .map_err(err)?;
        Ok(Sink {
            rec,
            layout_sent: std::sync::atomic::AtomicBool::new(false),
            statics: Default::default(),
            paths: Default::default(),
            case_order: Default::default(),
        })
    }

    /// True the first time `key` is asked for.
    fn once(&self, key: &str) -> bool {
        self.statics
            .lock()
            .map(|mut s| s.insert(key.to_string()))
            .unwrap_or(true)
    }

    /// Send the viewer layout once: framed on `framing` (a wheel to look at) when given.
    fn layout(&self, framing: Option<&super::blueprint::Framing>) -> Result<()> {
        if self
            .layout_sent
            .swap(true, std::sync::atomic::Ordering::SeqCst)
        {
            return Ok(());
        }
        super::blueprint::send(&self.rec, "wishbone", framing)
    }

    /// The links' URDF visuals (static, in each link's frame) and the design hardpoints, under
    /// `world/<case>/`.
    pub fn mechanism(&self, case: &str, m: &Mechanism, urdf_dir: &Path) -> Result<()> {
        let r = &self.rec;
        if let Some(t) = &m.tire {
            let c = m.links[t.link].frame_origin;
            self.layout(Some(&super::blueprint::Framing {
                wheel: [c.x, c.y, c.z],
                case: case.to_string(),
                car: m.free_chassis().map(|ch| m.links[ch].com.into()),
            }))?;
        }
        for (i, l) in m.links.iter().enumerate() {
            if i == m.root {
                continue;
            }
            let is_wheel = m.tires.iter().any(|t| t.link == i);
            let drawn_from_hardpoints =
                crate::kinematics::linkage::Geometry::from_mechanism(m).is_ok();
            if is_wheel {
                self.tyre(case, m, i)?;
            }
            for (k, v) in l.visuals.iter().enumerate() {
                let path = format!("world/{case}/{}/visual_{k}", l.name);
                let tf = rerun::Transform3D::from_translation_rotation(
                    f3(v.origin.into()),
                    quat_rpy(&v.rot),
                );
                r.log_static(path.as_str(), &tf).map_err(err)?;
                // The chassis faint, so that it hides none of the linkage; the links faint too
                // when the linkage is drawn from its hardpoints (arms as triangles).
                let colour = if Some(i) == m.rig_chassis() || Some(i) == m.free_chassis() {
                    rerun::Color::from_unmultiplied_rgba(150, 160, 175, 40)
                } else if drawn_from_hardpoints {
                    rerun::Color::from_unmultiplied_rgba(150, 160, 175, 90)
                } else {
                    rerun::Color::from_rgb(150, 160, 175)
                };
                match &v.shape {
                    VisualShape::Box { size } => r.log_static(
                        path.as_str(),
                        &rerun::Boxes3D::from_half_sizes([[
                            size[0] as f32 / 2.0,
                            size[1] as f32 / 2.0,
                            size[2] as f32 / 2.0,
                        ]])
                        .with_colors([colour]),
                    ),
                    // The wheel's disc drawn as its rim inside the tyre (drawn below).
                    VisualShape::Cylinder { radius, length } => r.log_static(
                        path.as_str(),
                        &rerun::Cylinders3D::from_lengths_and_radii(
                            [*length as f32 * if is_wheel { 0.8 } else { 1.0 }],
                            [*radius as f32 * if is_wheel { 0.62 } else { 1.0 }],
                        )
                        .with_colors([if is_wheel {
                            rerun::Color::from_rgb(190, 195, 205)
                        } else {
                            colour
                        }]),
                    ),
                    VisualShape::Sphere { radius } => r.log_static(
                        path.as_str(),
                        &rerun::Ellipsoids3D::from_radii([*radius as f32]).with_colors([colour]),
                    ),
                    VisualShape::Capsule { radius, length } => r.log_static(
                        path.as_str(),
                        &rerun::Capsules3D::from_lengths_and_radii(
                            [*length as f32],
                            [*radius as f32],
                        )
                        .with_colors([colour]),
                    ),
                    VisualShape::Mesh { filename, .. } => {
                        let f = urdf_dir.join(filename.trim_start_matches("file://"));
                        match rerun::Asset3D::from_file_path(&f) {
                            Ok(a) => r.log_static(path.as_str(), &a),
                            Err(_) => Ok(()),
                        }
                    }
                }
                .map_err(err)?;
            }
        }
        let (pts, labels): (Vec<[f32; 3]>, Vec<String>) = m
            .hardpoints
            .iter()
            .map(|h| (f3(h.point.into()), h.name.clone()))
            .unzip();
        r.log_static(
            format!("world/{case}/hardpoints"),
            // Labels on demand (hover or the selection panel): shown, they pile onto each other.
            &rerun::Points3D::new(pts)
                .with_labels(labels)
                .with_show_labels(false)
                .with_radii([0.008]),
        )
        .map_err(err)?;
        Ok(())
    }

    /// The tyre as a torus in its wheel's frame: outer radius the tyre's, tube radius half
    /// its width (the wheel's cylinder visual, else 0.2 m).
    fn tyre(&self, case: &str, m: &Mechanism, wheel: usize) -> Result<()> {
        let (Some(t), Some(j)) = (
            m.tires.iter().find(|t| t.link == wheel),
            m.parent_joint(wheel),
        ) else {
            return Ok(());
        };
        let w = crate::plant::multibody::tyre_width(m, wheel);
        let minor = (0.5 * w).min(0.45 * t.radius);
        let a = m.links[wheel].frame_rot.inverse() * j.axis;
        let (v, n, tri) = super::drawing::torus([a.x, a.y, a.z], t.radius - minor, minor, 48, 12);
        self.rec
            .log_static(
                format!("world/{case}/{}/tyre", m.links[wheel].name),
                &rerun::Mesh3D::new(v)
                    .with_vertex_normals(n)
                    .with_triangle_indices(tri)
                    .with_albedo_factor(rerun::datatypes::Rgba32::from_rgb(45, 45, 50)),
            )
            .map_err(err)
    }

    /// The moving corner: link transforms, force lines, tyre contact and post on `sim_time`,
    /// each entity sent as one columnar chunk.
    pub fn frames(&self, case: &str, frames: &[(f64, Frame3d)]) -> Result<()> {
        let r = &self.rec;
        let Some((_, first)) = frames.first() else {
            return Ok(());
        };
        let times = || rerun::TimeColumn::new_duration_secs("sim_time", frames.iter().map(|f| f.0));
        for (li, (name, ..)) in first.links.iter().enumerate() {
            let tr: Vec<[f32; 3]> = frames.iter().map(|f| f3(f.1.links[li].1)).collect();
            let q: Vec<rerun::Quaternion> = frames
                .iter()
                .map(|f| {
                    let q = f.1.links[li].2;
                    rerun::Quaternion::from_xyzw([
                        q[0] as f32,
                        q[1] as f32,
                        q[2] as f32,
                        q[3] as f32,
                    ])
                })
                .collect();
            let cols = rerun::Transform3D::update_fields()
                .with_many_translation(tr)
                .with_many_quaternion(q)
                .columns_of_unit_batches()
                .map_err(err)?;
            r.send_columns(format!("world/{case}/{name}"), [times()], cols)
                .map_err(err)?;
        }
        for (k, (name, ..)) in first.lines.iter().enumerate() {
            let kind = first.line_kinds.get(k).copied().unwrap_or_default();
            self.force_line(case, name, k, kind, frames)?;
        }
        if first.linkage.is_some() {
            self.arms(case, frames)?;
        }
        if first.patch.is_some() {
            let centres: Vec<[f32; 3]> = frames
                .iter()
                .map(|f| f.1.patch.map_or([0.0; 3], |p| f3(p.0)))
                .collect();
            let halves: Vec<[f32; 3]> = frames
                .iter()
                .map(|f| {
                    f.1.patch
                        .map_or([0.0; 3], |p| [0.5 * p.1 as f32, 0.5 * p.2 as f32, 0.003])
                })
                .collect();
            let n = centres.len();
            let cols = rerun::Boxes3D::from_centers_and_half_sizes(centres, halves)
                .with_colors(vec![rerun::Color::from_rgb(200, 60, 60); n])
                .columns_of_unit_batches()
                .map_err(err)?;
            r.send_columns(format!("world/{case}/tire/patch"), [times()], cols)
                .map_err(err)?;
        }
        if first.contact.is_some() {
            let pts: Vec<[f32; 3]> = frames
                .iter()
                .map(|f| f.1.contact.map_or([0.0; 3], |c| f3(c.0)))
                .collect();
            let vecs: Vec<[f32; 3]> = frames
                .iter()
                .map(|f| {
                    f.1.contact.map_or([0.0; 3], |c| {
                        f3([c.1[0] * 2e-5, c.1[1] * 2e-5, c.1[2] * 2e-5])
                    })
                })
                .collect();
            let cols = rerun::Points3D::new(pts.clone())
                .with_radii(vec![0.01f32; frames.len()])
                .columns_of_unit_batches()
                .map_err(err)?;
            r.send_columns(format!("world/{case}/tire/contact"), [times()], cols)
                .map_err(err)?;
            let red = vec![rerun::Color::from_rgb(230, 60, 60); frames.len()];
            let cols = rerun::Arrows3D::from_vectors(vecs)
                .with_origins(pts)
                .with_colors(red)
                .columns_of_unit_batches()
                .map_err(err)?;
            r.send_columns(format!("world/{case}/tire/force"), [times()], cols)
                .map_err(err)?;
        }
        if first.construction.is_some() {
            self.construction(case, frames)?;
        }
        if !first.readout.is_empty() {
            let texts: Vec<String> = frames
                .iter()
                .map(|f| {
                    let lines: Vec<String> =
                        f.1.readout
                            .iter()
                            .map(|(k, v)| format!("- {k}: {}", crate::output::fmt_num(*v, 4)))
                            .collect();
                    format!("**{case}** at t = {:.2} s\n\n{}", f.0, lines.join("\n"))
                })
                .collect();
            let cols = rerun::TextDocument::update_fields()
                .with_many_text(texts)
                .with_many_media_type(vec![rerun::MediaType::markdown(); frames.len()])
                .columns_of_unit_batches()
                .map_err(err)?;
            r.send_columns(format!("readout/{case}"), [times()], cols)
                .map_err(err)?;
        }
        if first.road.is_some() && !first.on_surface {
            let centres: Vec<[f32; 3]> = frames
                .iter()
                .map(|f| {
                    f.1.road.map_or([0.0; 3], |(z, xy)| {
                        [xy[0] as f32, xy[1] as f32, z as f32 - 0.025]
                    })
                })
                .collect();
            let n = centres.len();
            let cols = rerun::Boxes3D::from_centers_and_half_sizes(
                centres,
                vec![[0.25f32, 0.15, 0.025]; n],
            )
            .with_colors(vec![rerun::Color::from_rgb(90, 90, 90); n])
            .columns_of_unit_batches()
            .map_err(err)?;
            r.send_columns(format!("world/{case}/road/post"), [times()], cols)
                .map_err(err)?;
        }
        // A car's corners, each under its own name.
        for (j, (name, _)) in first.corners.iter().enumerate() {
            let sub: Vec<(f64, Frame3d)> = frames
                .iter()
                .filter_map(|f| f.1.corners.get(j).map(|c| (f.0, c.1.clone())))
                .collect();
            self.frames(&format!("{case}/{name}"), &sub)?;
        }
        Ok(())
    }

    /// One force line of the frames as what it is: a spring as a coil coloured by its force
    /// against the static one, a damper as body and rod, a coilover as both, a stop as a
    /// bumper that turns red when engaged, anything else as a plain line.
    fn force_line(
        &self,
        case: &str,
        name: &str,
        k: usize,
        kind: crate::plant::LineKind,
        frames: &[(f64, Frame3d)],
    ) -> Result<()> {
        use super::drawing;
        use crate::plant::LineKind;
        let r = &self.rec;
        let n = frames.len();
        let times = || rerun::TimeColumn::new_duration_secs("sim_time", frames.iter().map(|f| f.0));
        let ends = |f: &Frame3d| (f.lines[k].2, f.lines[k].1, f.lines[k].3);
        let rgb = |c: [u8; 3]| rerun::Color::from_rgb(c[0], c[1], c[2]);
        let path = format!("world/{case}/lines/{name}");
        let send = |path: String,
                    strips: Vec<Vec<[f32; 3]>>,
                    colours: Vec<rerun::Color>,
                    radii: Vec<f32>,
                    per_frame: usize|
         -> Result<()> {
            let cols = rerun::LineStrips3D::update_fields()
                .with_strips(strips)
                .with_colors(colours)
                .with_radii(radii)
                .columns(vec![per_frame; n])
                .map_err(err)?;
            r.send_columns(path, [times()], cols).map_err(err)
        };
        let coil = |static_n: f64| -> Result<()> {
            let strips = frames
                .iter()
                .map(|f| {
                    let (b, t, _) = ends(&f.1);
                    drawing::helix(b, t, 0.045, 6.5, 14)
                })
                .collect();
            let colours = frames
                .iter()
                .map(|f| rgb(drawing::spring_colour(ends(&f.1).2, static_n)))
                .collect();
            send(format!("{path}/coil"), strips, colours, vec![0.006; n], 1)
        };
        let damper = |design_m: f64, colour_by_force: bool| -> Result<()> {
            let (mut strips, mut colours, mut radii) = (Vec::new(), Vec::new(), Vec::new());
            for f in frames {
                let (b, t, force) = ends(&f.1);
                let (body, rod) = drawing::damper(b, t, design_m);
                strips.push(body.to_vec());
                strips.push(rod.to_vec());
                colours.push(if colour_by_force {
                    rgb(drawing::damper_colour(force))
                } else {
                    rerun::Color::from_rgb(110, 110, 110)
                });
                colours.push(rerun::Color::from_rgb(210, 210, 215));
                radii.extend([0.022f32, 0.008]);
            }
            send(format!("{path}/damper"), strips, colours, radii, 2)
        };
        match kind {
            LineKind::Spring { static_n } => coil(static_n),
            LineKind::Coilover { static_n, design_m } => {
                coil(static_n)?;
                damper(design_m, false)
            }
            LineKind::Damper { design_m } => damper(design_m, true),
            LineKind::Stop { bump, .. } => {
                // A bumper at the mount (bump stop) or at the damper body's top (rebound).
                let (mut strips, mut colours) = (Vec::new(), Vec::new());
                for f in frames {
                    let (b, t, _) = ends(&f.1);
                    let engaged = matches!(
                        f.1.line_kinds.get(k),
                        Some(LineKind::Stop { engaged: true, .. })
                    );
                    let len = ((0..3).map(|i| (t[i] - b[i]).powi(2)).sum::<f64>()).sqrt();
                    let u: [f64; 3] = std::array::from_fn(|i| (t[i] - b[i]) / len.max(1e-9));
                    let (a, c) = if bump {
                        (t, std::array::from_fn(|i| t[i] - u[i] * 0.05))
                    } else {
                        let top = 0.55 * len;
                        (
                            std::array::from_fn(|i| b[i] + u[i] * top),
                            std::array::from_fn(|i| b[i] + u[i] * (top - 0.03)),
                        )
                    };
                    strips.push(vec![f3(a), f3(c)]);
                    colours.push(if engaged {
                        rerun::Color::from_rgb(235, 40, 40)
                    } else {
                        rerun::Color::from_rgb(60, 60, 60)
                    });
                }
                send(format!("{path}/bumper"), strips, colours, vec![0.03; n], 1)
            }
            LineKind::Plain => {
                let strips = frames
                    .iter()
                    .map(|f| {
                        let (b, t, _) = ends(&f.1);
                        vec![f3(b), f3(t)]
                    })
                    .collect();
                send(
                    path,
                    strips,
                    vec![rerun::Color::from_rgb(200, 200, 60); n],
                    vec![0.006; n],
                    1,
                )
            }
        }
    }

    /// The A-arms as triangles between their pivots and ball joint (with thick edges), the
    /// tie rod between its balls, and the wheel centre's path (its last 400 points, drawn
    /// every tenth frame and carried across live batches).
    fn arms(&self, case: &str, frames: &[(f64, Frame3d)]) -> Result<()> {
        let r = &self.rec;
        let n = frames.len();
        let times = || rerun::TimeColumn::new_duration_secs("sim_time", frames.iter().map(|f| f.0));
        let pts: Vec<crate::plant::LinkagePoints> =
            frames.iter().filter_map(|f| f.1.linkage).collect();
        if pts.len() != n {
            return Ok(());
        }
        let path = |p: &str| format!("world/{case}/linkage/{p}");
        let verts: Vec<[f32; 3]> = pts
            .iter()
            .flat_map(|p| [p.lca_f, p.lca_u, p.lca_b, p.uca_f, p.uca_u, p.uca_b].map(f3))
            .collect();
        let cols = rerun::Mesh3D::update_fields()
            .with_vertex_positions(verts)
            .columns(vec![6; n])
            .map_err(err)?;
        r.send_columns(path("arms"), [times()], cols).map_err(err)?;
        let edges: Vec<Vec<[f32; 3]>> = pts
            .iter()
            .flat_map(|p| {
                [
                    vec![f3(p.lca_f), f3(p.lca_u), f3(p.lca_b)],
                    vec![f3(p.uca_f), f3(p.uca_u), f3(p.uca_b)],
                    vec![f3(p.tierod_c), f3(p.tierod_u)],
                ]
            })
            .collect();
        let cols = rerun::LineStrips3D::update_fields()
            .with_strips(edges)
            .columns(vec![3; n])
            .map_err(err)?;
        r.send_columns(path("edges"), [times()], cols)
            .map_err(err)?;
        if self.once(&format!("arms:{case}")) {
            r.log_static(
                path("arms"),
                &rerun::Mesh3D::update_fields()
                    .with_triangle_indices([[0u32, 1, 2], [3, 4, 5]])
                    .with_albedo_factor(rerun::datatypes::Rgba32::from_unmultiplied_rgba(
                        90, 140, 210, 150,
                    )),
            )
            .map_err(err)?;
            r.log_static(
                path("edges"),
                &rerun::LineStrips3D::update_fields()
                    .with_colors([rerun::Color::from_rgb(60, 100, 170)])
                    .with_radii([0.008]),
            )
            .map_err(err)?;
            r.log_static(
                path("wheel_path"),
                &rerun::LineStrips3D::update_fields()
                    .with_colors([rerun::Color::from_rgb(250, 250, 250)])
                    .with_radii([0.002]),
            )
            .map_err(err)?;
        }
        // The wheel centre's path, carried across batches.
        let mut history = self.paths.lock().map_err(|_| err("path lock"))?;
        let h = history.entry(case.to_string()).or_default();
        let (mut strips, mut at) = (Vec::new(), Vec::new());
        for (f, p) in frames.iter().zip(&pts) {
            h.push_back(f3(p.spindle));
            if h.len() > 400 {
                h.pop_front();
            }
            h.count_seen += 1;
            if h.count_seen % 10 == 1 {
                strips.push(h.iter().copied().collect::<Vec<_>>());
                at.push(f.0);
            }
        }
        if !strips.is_empty() {
            let m = strips.len();
            let cols = rerun::LineStrips3D::update_fields()
                .with_strips(strips)
                .columns(vec![1; m])
                .map_err(err)?;
            r.send_columns(
                path("wheel_path"),
                [rerun::TimeColumn::new_duration_secs("sim_time", at)],
                cols,
            )
            .map_err(err)?;
        }
        Ok(())
    }

    /// The construction lines at every frame under `world/<case>/construction/`: the arm lines
    /// extended to the instant centre (front view), the line from the contact patch through it
    /// to the roll centre, the two centres labelled, and the kingpin axis extended to the
    /// ground.
    fn construction(&self, case: &str, frames: &[(f64, Frame3d)]) -> Result<()> {
        let r = &self.rec;
        let times = || rerun::TimeColumn::new_duration_secs("sim_time", frames.iter().map(|f| f.0));
        let p3 = |v: &nalgebra::Vector3<f64>| [v.x as f32, v.y as f32, v.z as f32];
        let cons: Vec<&crate::kinematics::linkage::Construction> = frames
            .iter()
            .filter_map(|f| f.1.construction.as_ref())
            .collect();
        if cons.len() != frames.len() {
            return Ok(());
        }
        let n = frames.len();
        let path = |p: &str| format!("world/{case}/construction/{p}");
        let first_time = self.once(&format!("construction:{case}"));
        // Arm lines: pivot axis → ball joint → instant centre (or just the arm when parallel).
        let arms: Vec<Vec<Vec<[f32; 3]>>> = cons
            .iter()
            .map(|c| {
                let end = |a: &nalgebra::Vector3<f64>, b: &nalgebra::Vector3<f64>| {
                    let mut s = vec![p3(a), p3(b)];
                    if let Some(ic) = &c.instant_centre {
                        s.push(p3(ic));
                    }
                    s
                };
                vec![end(&c.lower_axis, &c.lca_u), end(&c.upper_axis, &c.uca_u)]
            })
            .collect();
        let orange = rerun::Color::from_rgb(255, 150, 40);
        let cols = rerun::LineStrips3D::update_fields()
            .with_strips(arms.into_iter().flatten().collect::<Vec<_>>())
            .columns(vec![2; n])
            .map_err(err)?;
        r.send_columns(path("arm_lines"), [times()], cols)
            .map_err(err)?;
        if first_time {
            r.log_static(
                path("arm_lines"),
                &rerun::LineStrips3D::update_fields()
                    .with_colors([orange])
                    .with_radii([0.004]),
            )
            .map_err(err)?;
        }
        let rc_lines: Vec<Vec<[f32; 3]>> = cons
            .iter()
            .map(|c| match &c.roll_centre {
                Some(rc) => vec![p3(&c.contact), p3(rc)],
                None => vec![p3(&c.contact), p3(&c.contact)],
            })
            .collect();
        let cols = rerun::LineStrips3D::update_fields()
            .with_strips(rc_lines)
            .columns(vec![1; n])
            .map_err(err)?;
        r.send_columns(path("roll_centre_line"), [times()], cols)
            .map_err(err)?;
        if first_time {
            r.log_static(
                path("roll_centre_line"),
                &rerun::LineStrips3D::update_fields()
                    .with_colors([rerun::Color::from_rgb(230, 80, 200)])
                    .with_radii([0.002]),
            )
            .map_err(err)?;
        }
        for (name, label, get) in [
            (
                "instant_centre",
                "IC",
                (|c: &crate::kinematics::linkage::Construction| c.instant_centre)
                    as fn(
                        &crate::kinematics::linkage::Construction,
                    ) -> Option<nalgebra::Vector3<f64>>,
            ),
            (
                "roll_centre",
                "RC",
                |c: &crate::kinematics::linkage::Construction| c.roll_centre,
            ),
        ] {
            // A centre at infinity (parallel arms) is logged at the contact, hidden by radius 0.
            let pts: Vec<[f32; 3]> = cons
                .iter()
                .map(|c| get(c).map_or(p3(&c.contact), |v| p3(&v)))
                .collect();
            let radii: Vec<f32> = cons
                .iter()
                .map(|c| if get(c).is_some() { 0.012 } else { 0.0 })
                .collect();
            let cols = rerun::Points3D::new(pts)
                .with_radii(radii)
                .columns_of_unit_batches()
                .map_err(err)?;
            r.send_columns(path(name), [times()], cols).map_err(err)?;
            if first_time {
                r.log_static(
                    path(name),
                    &rerun::Points3D::update_fields()
                        .with_labels([label])
                        .with_colors([rerun::Color::from_rgb(230, 80, 200)]),
                )
                .map_err(err)?;
            }
        }
        // Side view: the pivot axes projected to the wheel's plane, extended to their
        // instant centre (drawn at most 3 m out), and the line from the contact patch to it.
        let cap = |c: &crate::kinematics::linkage::Construction, from: &nalgebra::Vector3<f64>| {
            c.side_instant_centre.map_or(*from, |ic| {
                let d = ic - from;
                if d.norm() > 3.0 {
                    from + d * (3.0 / d.norm())
                } else {
                    ic
                }
            })
        };
        let side: Vec<Vec<[f32; 3]>> = cons
            .iter()
            .flat_map(|c| {
                let s = &c.side_pivots;
                [
                    vec![p3(&s[0]), p3(&s[1]), p3(&cap(c, &s[1]))],
                    vec![p3(&s[2]), p3(&s[3]), p3(&cap(c, &s[3]))],
                    vec![p3(&c.contact), p3(&cap(c, &c.contact))],
                ]
            })
            .collect();
        let cols = rerun::LineStrips3D::update_fields()
            .with_strips(side)
            .columns(vec![3; n])
            .map_err(err)?;
        r.send_columns(path("side_view"), [times()], cols)
            .map_err(err)?;
        let svic: Vec<[f32; 3]> = cons.iter().map(|c| p3(&cap(c, &c.contact))).collect();
        let cols = rerun::Points3D::new(svic)
            .with_radii(vec![0.01f32; n])
            .columns_of_unit_batches()
            .map_err(err)?;
        r.send_columns(path("side_instant_centre"), [times()], cols)
            .map_err(err)?;
        // Scrub radius (across) and caster trail (along) on the ground, from the contact
        // patch to where the kingpin axis meets the ground.
        let ground: Vec<Vec<[f32; 3]>> = cons
            .iter()
            .map(|c| {
                let k = c.kingpin_ground;
                let corner = nalgebra::Vector3::new(c.contact.x, k.y, c.contact.z);
                vec![p3(&c.contact), p3(&corner), p3(&k)]
            })
            .collect();
        let cols = rerun::LineStrips3D::update_fields()
            .with_strips(ground)
            .columns(vec![1; n])
            .map_err(err)?;
        r.send_columns(path("scrub_trail"), [times()], cols)
            .map_err(err)?;
        let marks: Vec<[f32; 3]> = cons.iter().map(|c| p3(&c.kingpin_ground)).collect();
        let cols = rerun::Points3D::new(marks)
            .with_radii(vec![0.006f32; n])
            .columns_of_unit_batches()
            .map_err(err)?;
        r.send_columns(path("kingpin_ground"), [times()], cols)
            .map_err(err)?;
        if first_time {
            let cyan = rerun::Color::from_rgb(60, 200, 230);
            for (e, radius) in [("side_view", 0.003f32), ("scrub_trail", 0.004)] {
                r.log_static(
                    path(e),
                    &rerun::LineStrips3D::update_fields()
                        .with_colors([cyan])
                        .with_radii([radius]),
                )
                .map_err(err)?;
            }
            // Labels on hover (the values are in the readout).
            for (e, label) in [
                ("side_instant_centre", "SVIC"),
                ("kingpin_ground", "kingpin at ground"),
            ] {
                r.log_static(
                    path(e),
                    &rerun::Points3D::update_fields()
                        .with_colors([cyan])
                        .with_labels([label])
                        .with_show_labels(false),
                )
                .map_err(err)?;
            }
        }
        let kp: Vec<Vec<[f32; 3]>> = cons
            .iter()
            .map(|c| vec![p3(&c.uca_u), p3(&c.lca_u), p3(&c.kingpin_ground)])
            .collect();
        let cols = rerun::LineStrips3D::update_fields()
            .with_strips(kp)
            .columns(vec![1; n])
            .map_err(err)?;
        r.send_columns(path("kingpin_axis"), [times()], cols)
            .map_err(err)?;
        if first_time {
            r.log_static(
                path("kingpin_axis"),
                &rerun::LineStrips3D::update_fields()
                    .with_colors([rerun::Color::from_rgb(60, 200, 120)])
                    .with_radii([0.002]),
            )
            .map_err(err)?;
        }
        Ok(())
    }

    /// The road driven over: at each frame the 3 m of it around the wheel (profile (ξ m, z m)
    /// in road coordinates, the wheel at ξ = speed·t), as a mesh strip at lateral position `y`.
    pub fn road_surface(
        &self,
        case: &str,
        profile: &[(f64, f64)],
        y: f64,
        speed: f64,
        times: &[f64],
        wheel_x: f64,
    ) -> Result<()> {
        let r = &self.rec;
        let path = format!("world/{case}/road/surface");
        let grey = rerun::Color::from_rgb(110, 110, 105);
        for t in times {
            let here = speed * t;
            let win: Vec<&(f64, f64)> = profile
                .iter()
                .filter(|(x, _)| (x - wheel_x - here).abs() <= 1.5)
                .collect();
            if win.len() < 2 {
                continue;
            }
            let mut pos = Vec::with_capacity(2 * win.len());
            for (x, z) in &win {
                let xw = (x - here) as f32;
                pos.push([xw, (y - 0.15) as f32, *z as f32]);
                pos.push([xw, (y + 0.15) as f32, *z as f32]);
            }
            let tri: Vec<[u32; 3]> = (0..win.len() as u32 - 1)
                .flat_map(|i| {
                    [
                        [2 * i, 2 * i + 1, 2 * i + 2],
                        [2 * i + 1, 2 * i + 3, 2 * i + 2],
                    ]
                })
                .collect();
            let n = pos.len();
            r.set_duration_secs("sim_time", *t);
            r.log(
                path.as_str(),
                &rerun::Mesh3D::new(pos)
                    .with_triangle_indices(tri)
                    .with_vertex_colors(vec![grey; n]),
            )
            .map_err(err)?;
        }
        Ok(())
    }

    /// Remember the order of a scene's cases (named with `prefix`), which sets their colours.
    fn register_cases(&self, sc: &crate::scene::Scene, prefix: &str) {
        if let Ok(mut m) = self.case_order.lock() {
            for (k, c) in sc.cases.iter().enumerate() {
                m.insert(format!("{prefix}{}", c.name), k);
            }
        }
    }

    /// A series' colour and width: its case's colour from the shared palette; a lumped
    /// model's series (`<case>/quarter_car`, `<case>/full_car`) thinner than the multibody's.
    fn series_style(&self, series: &str) -> Option<(rerun::Color, f32)> {
        let m = self.case_order.lock().ok()?;
        let (case, model) = match m.get(series) {
            Some(_) => (series, ""),
            None => series.rsplit_once('/')?,
        };
        let [r, g, b] = crate::output::palette::case(*m.get(case)?);
        let width = if model == "quarter_car" || model == "full_car" {
            1.0
        } else {
            2.0
        };
        Some((rerun::Color::from_rgb(r, g, b), width))
    }

    /// Every signal of a record under `plots/<signal>/<series>` on `sim_time`.
    pub fn plots(&self, series: &str, rec: &Record) -> Result<()> {
        let r = &self.rec;
        if rec.time.is_empty() {
            return Ok(());
        }
        let style = self.series_style(series);
        for (name, col) in rec.names.iter().zip(&rec.columns) {
            let path = format!("plots/{name}/{series}");
            if self.once(&format!("series:{path}")) {
                let mut lines = rerun::SeriesLines::new().with_names([series]);
                if let Some((colour, width)) = style {
                    lines = lines.with_colors([colour]).with_widths([width]);
                }
                r.log_static(path.as_str(), &lines).map_err(err)?;
            }
            let times = rerun::TimeColumn::new_duration_secs("sim_time", rec.time.iter().copied());
            let cols = rerun::Scalars::new(col.iter().copied())
                .columns_of_unit_batches()
                .map_err(err)?;
            r.send_columns(path.as_str(), [times], cols).map_err(err)?;
        }
        Ok(())
    }

    /// A scene's results: each case's mechanism, frames, the road surface under a wheel that
    /// drives, and its signals, under `world/{prefix}{case}` and `plots/…`.
    pub fn scene(
        &self,
        sc: &crate::scene::Scene,
        prefix: &str,
        results: &[crate::experiment::simulate::CaseResult],
    ) -> Result<()> {
        self.scene_before(sc, prefix)?;
        for (c, r) in sc.cases.iter().zip(results) {
            let name = format!("{prefix}{}", c.name);
            self.frames(&name, &r.frames)?;
            self.plots(&name, &r.record)?;
        }
        self.scene_after(sc, prefix, results)
    }

    /// What a scene's recording needs before its runs: each case's mechanism, placed.
    pub fn scene_before(&self, sc: &crate::scene::Scene, prefix: &str) -> Result<()> {
        self.register_cases(sc, prefix);
        for (i, c) in sc.cases.iter().enumerate() {
            let name = format!("{prefix}{}", c.name);
            match &c.model {
                crate::scene::ModelSpec::Multibody(m) => {
                    let dir = m.urdf_path.parent().unwrap_or(Path::new("."));
                    self.mechanism(&name, &m.mechanism, dir)?;
                    self.place_case(&name, i, &m.mechanism)?;
                }
                crate::scene::ModelSpec::Car(car) => {
                    let mech = crate::kinematics::car::assemble(&car.spec, &car.front, &car.rear)
                        .map_err(|e| {
                        Error::usage(format!("{}: {e}", car.car_path.display()))
                    })?;
                    let dir = car.car_path.parent().unwrap_or(Path::new("."));
                    self.mechanism(&name, &mech, dir)?;
                    self.place_case(&name, i, &mech)?;
                }
                _ => {}
            }
        }
        Ok(())
    }

    /// What a scene's recording needs after its runs: the road surface under a wheel that
    /// drives (its extent follows the frames).
    pub fn scene_after(
        &self,
        sc: &crate::scene::Scene,
        prefix: &str,
        results: &[crate::experiment::simulate::CaseResult],
    ) -> Result<()> {
        for (c, r) in sc.cases.iter().zip(results) {
            self.road_strips(c, &format!("{prefix}{}", c.name), &r.frames)?;
        }
        Ok(())
    }

    /// The road under each wheel of case `c`, recorded as `name`, when it drives: at every
    /// frame the strip of its own track around the wheel, at the post's static level.
    pub fn road_strips(
        &self,
        c: &crate::scene::Case,
        name: &str,
        frames: &[(f64, Frame3d)],
    ) -> Result<()> {
        use crate::road::{Mode, Side, WheelSite};
        let (Mode::Distance { speed_mps }, Some((_, f0))) = (c.road.mode, frames.first()) else {
            return Ok(());
        };
        let times: Vec<f64> = frames.iter().map(|f| f.0).collect();
        let len = speed_mps * c.sim.duration_s + 4.0;
        // One wheel's track of the road (wheel `j` of `sites`), as (world x, z).
        let track = |sites: &[WheelSite], j: usize, z_post: f64, x: f64| {
            let wr = c.road.bind(sites);
            let (mut z, mut v) = (vec![0.0; sites.len()], vec![0.0; sites.len()]);
            wr.sample(0.0, false, &mut z, &mut v);
            let base = z_post - z[j];
            (0..=((len / 0.02) as usize))
                .map(|i| {
                    let xi = -2.0 + i as f64 * 0.02;
                    wr.sample(xi / speed_mps, false, &mut z, &mut v);
                    (x + xi, base + z[j])
                })
                .collect::<Vec<(f64, f64)>>()
        };
        if let Some((z_post, xy)) = f0.road {
            let site = [WheelSite {
                x_m: 0.0,
                side: Side::Centre,
            }];
            let profile = track(&site, 0, z_post, xy[0]);
            self.road_surface(name, &profile, xy[1], speed_mps, &times, xy[0])?;
        }
        // A car: each corner's track, the rear after the wheelbase, left and right apart.
        let wheels: Vec<(f64, [f64; 2])> = f0.corners.iter().filter_map(|c| c.1.road).collect();
        if wheels.len() == f0.corners.len() && !wheels.is_empty() {
            let front = wheels
                .iter()
                .map(|w| w.1[0])
                .fold(f64::NEG_INFINITY, f64::max);
            let sites: Vec<WheelSite> = wheels
                .iter()
                .map(|(_, xy)| WheelSite {
                    x_m: xy[0] - front,
                    side: if xy[1] >= 0.0 {
                        Side::Left
                    } else {
                        Side::Right
                    },
                })
                .collect();
            for (j, (cn, _)) in f0.corners.iter().enumerate() {
                let (z_post, xy) = wheels[j];
                let profile = track(&sites, j, z_post, xy[0]);
                let at = format!("{name}/{cn}");
                self.road_surface(&at, &profile, xy[1], speed_mps, &times, xy[0])?;
            }
        }
        Ok(())
    }

    /// This sink as a live consumer of runs: batches go to `world/{prefix}{case}` and
    /// `plots/…/{prefix}{case}` as they are computed.
    pub fn live<'a>(&'a self, prefix: &str) -> LiveView<'a> {
        LiveView {
            sink: self,
            prefix: prefix.to_string(),
        }
    }

    /// Set case `i` of a scene apart from the others (1.5 m back along X per case, so the cases
    /// stand in a row behind the first, which the cameras frame) and name it above its chassis.
    fn place_case(&self, case: &str, i: usize, m: &Mechanism) -> Result<()> {
        let r = &self.rec;
        // Cars stand a car's length apart, corners a corner's.
        let spacing = if m.free_chassis().is_some() {
            6.0
        } else {
            CASE_SPACING_M
        };
        r.log_static(
            format!("world/{case}"),
            &rerun::Transform3D::from_translation([-spacing * i as f32, 0.0, 0.0]),
        )
        .map_err(err)?;
        if let Some(ch) = m.rig_chassis().or(m.free_chassis()) {
            let o = m.links[ch].frame_origin;
            r.log_static(
                format!("world/{case}/name"),
                &rerun::Points3D::new([[o.x as f32, o.y as f32, o.z as f32 + 0.45]])
                    .with_labels([case])
                    .with_radii([0.0]),
            )
            .map_err(err)?;
        }
        Ok(())
    }

    /// What a comparison's recording needs before its runs stream in: each case's
    /// mechanism, placed apart, and the views that take each model's batches (the multibody's
    /// frames and plots; the 2-DOF's plots and ghost).
    pub fn comparison_before<'a>(
        &'a self,
        sc: &crate::scene::Scene,
    ) -> Result<(CompareView<'a>, CompareView<'a>)> {
        self.register_cases(sc, "");
        let mut ghosts = std::collections::HashMap::new();
        for (i, c) in sc.cases.iter().enumerate() {
            if let crate::scene::ModelSpec::Multibody(m) = &c.model {
                let dir = m.urdf_path.parent().unwrap_or(Path::new("."));
                let mech = &m.mechanism;
                self.mechanism(&c.name, mech, dir)?;
                self.place_case(&c.name, i, mech)?;
                let origin = |l: Option<usize>, what: &str| -> Result<[f64; 3]> {
                    l.map(|l| mech.links[l].frame_origin.into()).ok_or_else(|| {
                        Error::usage(format!(
                            "{}: the mechanism has no {what} for the 2-DOF ghost",
                            m.urdf_path.display()
                        ))
                    })
                };
                let body = origin(mech.rig_chassis(), "chassis on a rig")?;
                let wheel = origin(mech.tire.as_ref().map(|t| t.link), "tyre")?;
                let every = (VISUAL_DT / c.sim.dt_s).round() as usize;
                ghosts.insert(c.name.clone(), GhostPlace::Corner(body, wheel, every));
            }
            if let crate::scene::ModelSpec::Car(car) = &c.model {
                let bad = |e: String| Error::usage(format!("{}: {e}", car.car_path.display()));
                let mech = crate::kinematics::car::assemble(&car.spec, &car.front, &car.rear)
                    .map_err(bad)?;
                let dir = car.car_path.parent().unwrap_or(Path::new("."));
                self.mechanism(&c.name, &mech, dir)?;
                self.place_case(&c.name, i, &mech)?;
                let st = crate::kinematics::car::statics(
                    &car.spec,
                    &car.front,
                    &car.rear,
                    car.gravity_mps2,
                )
                .map_err(bad)?;
                let cg = [0.0, 0.0, car.spec.cg_height_m + st.heave_m];
                let mut wheels = [[0.0; 3]; 4];
                for (k, t) in mech.tires.iter().enumerate().take(4) {
                    let p = st.contact_m[k];
                    wheels[k] = [p[0], p[1], p[2] + t.radius];
                }
                let half = [0.5 * (car.spec.wheelbase_m + 0.8), 0.6, 0.2];
                let every = (VISUAL_DT / c.sim.dt_s).round() as usize;
                ghosts.insert(
                    c.name.clone(),
                    GhostPlace::Car {
                        cg,
                        half,
                        wheels,
                        every,
                    },
                );
            }
        }
        Ok((
            CompareView {
                sink: self,
                ghosts: None,
            },
            CompareView {
                sink: self,
                ghosts: Some(ghosts),
            },
        ))
    }

    /// The 2-DOF's masses as ghost boxes beside the multibody (body over the chassis, wheel
    /// beside the wheel, 0.6 m outboard), following its body_z_m and wheel_z_m.
    pub fn ghost(
        &self,
        case: &str,
        rec: &Record,
        body: [f64; 3],
        wheel: [f64; 3],
        every: usize,
    ) -> Result<()> {
        let r = &self.rec;
        let (Some(zb), Some(zw)) = (rec.get("body_z_m"), rec.get("wheel_z_m")) else {
            return Ok(());
        };
        let ghost = rerun::Color::from_unmultiplied_rgba(120, 200, 255, 110);
        for (k, t) in rec.time.iter().enumerate().step_by(every.max(1)) {
            r.set_duration_secs("sim_time", *t);
            r.log(
                format!("world/{case}/ghost_2dof/body"),
                &rerun::Boxes3D::from_centers_and_half_sizes(
                    [[
                        body[0] as f32,
                        body[1] as f32 + 0.6,
                        (body[2] + zb[k]) as f32,
                    ]],
                    [[0.3, 0.15, 0.1]],
                )
                .with_colors([ghost]),
            )
            .map_err(err)?;
            r.log(
                format!("world/{case}/ghost_2dof/wheel"),
                &rerun::Boxes3D::from_centers_and_half_sizes(
                    [[
                        wheel[0] as f32,
                        wheel[1] as f32 + 0.6,
                        (wheel[2] + zw[k]) as f32,
                    ]],
                    [[0.15, 0.1, 0.15]],
                )
                .with_colors([ghost]),
            )
            .map_err(err)?;
        }
        Ok(())
    }

    /// The 7-DOF's body (a translucent box over the car's chassis, turned by its pitch and
    /// roll) and its four wheels (boxes at the wheel centres), following its `body_z_m`,
    /// `pitch_rad`, `roll_rad` and `<corner>_wheel_z_m`.
    pub fn car_ghost(
        &self,
        case: &str,
        rec: &Record,
        cg: [f64; 3],
        half: [f64; 3],
        wheels: &[[f64; 3]; 4],
        every: usize,
    ) -> Result<()> {
        let r = &self.rec;
        let (Some(z), Some(th), Some(ph)) = (
            rec.get("body_z_m"),
            rec.get("pitch_rad"),
            rec.get("roll_rad"),
        ) else {
            return Ok(());
        };
        let wz: Vec<&[f64]> = ["fl", "fr", "rl", "rr"]
            .iter()
            .filter_map(|c| rec.get(&format!("{c}_wheel_z_m")))
            .collect();
        let ghost = rerun::Color::from_unmultiplied_rgba(120, 200, 255, 90);
        for (k, t) in rec.time.iter().enumerate().step_by(every.max(1)) {
            r.set_duration_secs("sim_time", *t);
            let rot = nalgebra::Rotation3::from_euler_angles(ph[k], th[k], 0.0);
            r.log(
                format!("world/{case}/ghost_7dof/body"),
                &rerun::Boxes3D::from_centers_and_half_sizes(
                    [f3([cg[0], cg[1], cg[2] + z[k]])],
                    [f3(half)],
                )
                .with_quaternions([quat_rpy(&rot)])
                .with_colors([ghost]),
            )
            .map_err(err)?;
            if wz.len() == 4 {
                let centres: Vec<[f32; 3]> = (0..4)
                    .map(|i| f3([wheels[i][0], wheels[i][1], wheels[i][2] + wz[i][k]]))
                    .collect();
                r.log(
                    format!("world/{case}/ghost_7dof/wheels"),
                    &rerun::Boxes3D::from_centers_and_half_sizes(centres, [[0.3, 0.1, 0.3]; 4])
                        .with_colors([ghost]),
                )
                .map_err(err)?;
            }
        }
        Ok(())
    }

    /// A kinematics sweep: the linkage's points and lines, and each characteristic, on the
    /// `timeline` (`travel_mm` for a wheel-travel sweep, `rack_mm` for a rack sweep).
    pub fn kinematics(
        &self,
        m: &Mechanism,
        sweep: &[(f64, crate::kinematics::linkage::Pose)],
        g: &crate::kinematics::linkage::Geometry,
        values: &[(String, Vec<f64>)],
        timeline: &'static str,
    ) -> Result<()> {
        let r = &self.rec;
        let _ = m;
        let what = if timeline.starts_with("rack") {
            "rack travel"
        } else {
            "travel"
        };
        self.layout(Some(&super::blueprint::Framing {
            wheel: g.spindle.into(),
            case: "kinematics".into(),
            car: None,
        }))?;
        let p3 = |v: &nalgebra::Vector3<f64>| f3((*v).into());
        for (i, (travel, p)) in sweep.iter().enumerate() {
            r.set_time_sequence(timeline, (travel * 1000.0).round() as i64);
            // The construction lines at this travel, as in a simulation's frames.
            let c = crate::kinematics::linkage::Construction::at(g, p);
            let to_ic = |a: &nalgebra::Vector3<f64>, b: &nalgebra::Vector3<f64>| {
                let mut v = vec![p3(a), p3(b)];
                v.extend(c.instant_centre.iter().map(p3));
                v
            };
            r.log(
                "world/kinematics/construction/arm_lines",
                &rerun::LineStrips3D::new([
                    to_ic(&c.lower_axis, &c.lca_u),
                    to_ic(&c.upper_axis, &c.uca_u),
                ])
                .with_colors([rerun::Color::from_rgb(255, 150, 40)])
                .with_radii([0.004]),
            )
            .map_err(err)?;
            if let Some(rc) = &c.roll_centre {
                r.log(
                    "world/kinematics/construction/roll_centre_line",
                    &rerun::LineStrips3D::new([[p3(&c.contact), p3(rc)]])
                        .with_colors([rerun::Color::from_rgb(230, 80, 200)])
                        .with_radii([0.002]),
                )
                .map_err(err)?;
                r.log(
                    "world/kinematics/construction/roll_centre",
                    &rerun::Points3D::new([p3(rc)])
                        .with_labels(["RC"])
                        .with_radii([0.012]),
                )
                .map_err(err)?;
            }
            r.log(
                "world/kinematics/construction/kingpin_axis",
                &rerun::LineStrips3D::new([[p3(&c.uca_u), p3(&c.lca_u), p3(&c.kingpin_ground)]])
                    .with_colors([rerun::Color::from_rgb(60, 200, 120)])
                    .with_radii([0.002]),
            )
            .map_err(err)?;
            let lines: Vec<String> = values
                .iter()
                .filter(|(k, _)| {
                    [
                        "camber_deg",
                        "toe_deg",
                        "steer_deg",
                        "roll_centre_z_m",
                        "scrub_radius_m",
                        "rack_ratio_mm_per_deg",
                    ]
                    .contains(&k.as_str())
                })
                .map(|(k, v)| format!("- {k}: {}", crate::output::fmt_num(v[i], 4)))
                .collect();
            r.log(
                "readout/kinematics",
                &rerun::TextDocument::new(format!(
                    "**kinematics** at {:+.1} mm of {what}\n\n{}",
                    travel * 1e3,
                    lines.join("\n")
                ))
                .with_media_type(rerun::MediaType::markdown()),
            )
            .map_err(err)?;
            let pts = [p.lca_u, p.uca_u, p.tierod_u, p.spindle];
            r.log(
                "world/kinematics/points",
                &rerun::Points3D::new(pts.iter().map(|v| f3((*v).into())))
                    .with_labels(["LCA_U", "UCA_U", "TIEROD_U", "SPINDLE"])
                    .with_radii([0.01]),
            )
            .map_err(err)?;
            let arms = [
                [f3(g.lca_f.into()), f3(p.lca_u.into()), f3(g.lca_b.into())],
                [f3(g.uca_f.into()), f3(p.uca_u.into()), f3(g.uca_b.into())],
                [
                    f3(p.lca_u.into()),
                    f3(p.uca_u.into()),
                    f3(p.tierod_u.into()),
                ],
            ];
            r.log(
                "world/kinematics/arms",
                &rerun::LineStrips3D::new(arms).with_radii([0.006]),
            )
            .map_err(err)?;
            r.log(
                "world/kinematics/tie_rod",
                &rerun::LineStrips3D::new([[
                    f3((g.tierod_c + g.rack_axis.unwrap_or_default() * p.rack).into()),
                    f3(p.tierod_u.into()),
                ]])
                .with_radii([0.005]),
            )
            .map_err(err)?;
            for (name, vals) in values {
                r.log(
                    format!("plots/kinematics/{name}"),
                    &rerun::Scalars::single(vals[i]),
                )
                .map_err(err)?;
            }
        }
        Ok(())
    }

    /// Flush and close (the .rrd footer is written here).
    pub fn finish(self) {
        drop(self);
    }
}

/// A [`Sink`] receiving runs while they compute (see [`Sink::live`]).
pub struct LiveView<'a> {
    sink: &'a Sink,
    prefix: String,
}

impl crate::experiment::simulate::Live for LiveView<'_> {
    fn batch(&self, case: &str, part: &Record, frames: &[(f64, Frame3d)]) -> Result<()> {
        let name = format!("{}{case}", self.prefix);
        self.sink.frames(&name, frames)?;
        self.sink.plots(&name, part)
    }
}

/// A [`Sink`] receiving one model's batches of a comparison: the multibody's (frames and
/// plots under `<case>/multibody`) or, with the ghosts' places, the 2-DOF's (plots under
/// `<case>/quarter_car` and its ghost).
pub struct CompareView<'a> {
    sink: &'a Sink,
    /// Per case: the ghost's body and wheel origins and its frame decimation.
    ghosts: Option<std::collections::HashMap<String, GhostPlace>>,
}

/// Where a lumped model's ghost stands (m), and the frames it skips.
#[derive(Debug, Clone, Copy)]
enum GhostPlace {
    /// A 2-DOF beside its corner: its body's and wheel's origins.
    Corner([f64; 3], [f64; 3], usize),
    /// A 7-DOF over its car: the body's centre of gravity and half sizes, the wheel centres
    /// (fl, fr, rl, rr) at the static position.
    Car {
        cg: [f64; 3],
        half: [f64; 3],
        wheels: [[f64; 3]; 4],
        every: usize,
    },
}

impl crate::experiment::simulate::Live for CompareView<'_> {
    fn batch(&self, case: &str, part: &Record, frames: &[(f64, Frame3d)]) -> Result<()> {
        match &self.ghosts {
            None => {
                self.sink.frames(case, frames)?;
                self.sink.plots(&format!("{case}/multibody"), part)
            }
            Some(g) => match g.get(case) {
                Some(GhostPlace::Corner(body, wheel, every)) => {
                    self.sink.ghost(case, part, *body, *wheel, *every)?;
                    self.sink.plots(&format!("{case}/quarter_car"), part)
                }
                Some(GhostPlace::Car {
                    cg,
                    half,
                    wheels,
                    every,
                }) => {
                    self.sink
                        .car_ghost(case, part, *cg, *half, wheels, *every)?;
                    self.sink.plots(&format!("{case}/full_car"), part)
                }
                None => self.sink.plots(&format!("{case}/quarter_car"), part),
            },
        }
    }
}

impl Drop for Sink {
    /// A recording without a mechanism still gets its layout (before the footer is written).
    fn drop(&mut self) {
        let _ = self.layout(None);
    }
}
