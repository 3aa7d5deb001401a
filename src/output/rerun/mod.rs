//! Rerun recordings: the mechanism's links with their URDF visuals moving on `sim_time`,
//! the coilover and loop links as lines, the tyre's contact and force, the post, the
//! hardpoints, every signal under `plots/`, the 2-DOF as ghost boxes in `compare`, and the
//! kinematics sweep on a `travel_mm` timeline. ISO 8855 view coordinates (X forward, Y left,
//! Z up). The .rrd footer is written when the sink is dropped, on success or error.
//!
//! Here: the transport (open, layout, close); `visuals` the mechanism's static parts,
//! `frames` the per-frame drawing of a moving corner or car, `views` what each command logs.

use std::path::{Path, PathBuf};

use rerun::{RecordingStream, RecordingStreamBuilder};

use crate::error::{Error, Result};
use crate::model::mechanism::{Mechanism, VisualShape};
use crate::plant::Frame3d;
use crate::record::Record;

mod frames;
pub mod handling;
mod kc;
mod views;
mod visuals;
pub use views::{CompareView, LiveView};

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

/// Most 3D frames a scene's recording holds over all its cases: its weight in the viewer is
/// mostly its frames.
pub const FRAME_BUDGET: f64 = 1000.0;

/// The 3D frame interval for a scene's recording, s: [`VISUAL_DT`], or a multiple of it when
/// the cases together would draw more than [`FRAME_BUDGET`] frames.
pub fn visual_dt(sc: &crate::scene::Scene) -> f64 {
    let frames: f64 = sc.cases.iter().map(|c| c.sim.duration_s / VISUAL_DT).sum();
    VISUAL_DT * (frames / FRAME_BUDGET).ceil().max(1.0)
}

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
    /// Per case, the output samples of its whole run (for plotting a live batch's buckets).
    case_samples: std::sync::Mutex<std::collections::HashMap<String, usize>>,
    /// The layout to send once the command has logged its mechanisms: framed on the first
    /// with a tyre, hiding every mechanism's URDF shapes drawn over by its hardpoints.
    pending: std::sync::Mutex<Option<super::blueprint::Framing>>,
    /// The timeline 3D frames go on: `sim_time` (seconds), or a sequence of steps by name
    /// (the K&C rig's) when set.
    steps: std::sync::Mutex<Option<&'static str>>,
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
    /// The time column of 3D frames at `t`: seconds on `sim_time`, or step numbers on the
    /// sequence set by [`Sink::on_steps`].
    pub(crate) fn time_column(&self, t: impl IntoIterator<Item = f64>) -> rerun::TimeColumn {
        match *self.steps.lock().unwrap_or_else(|e| e.into_inner()) {
            Some(name) => {
                rerun::TimeColumn::new_sequence(name, t.into_iter().map(|x| x.round() as i64))
            }
            None => rerun::TimeColumn::new_duration_secs("sim_time", t),
        }
    }

    /// Put the 3D frames that follow on a sequence of steps (their times are step numbers).
    pub(crate) fn on_steps(&self, name: &'static str) {
        *self.steps.lock().unwrap_or_else(|e| e.into_inner()) = Some(name);
    }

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
            case_samples: Default::default(),
            pending: Default::default(),
            steps: Default::default(),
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

    /// Send the layout the logged mechanisms asked for ([`Sink::mechanism`]), once; with
    /// `compare` the difference plot and NRMSE table too.
    fn send_pending_layout(&self, compare: bool) -> Result<()> {
        let mut f = self.pending.lock().ok().and_then(|mut p| p.take());
        if let Some(f) = &mut f {
            f.compare = compare;
        }
        self.layout(f.as_ref())
    }

    /// Flush and close (the .rrd footer is written here).
    pub fn finish(self) {
        drop(self);
    }
}

impl Drop for Sink {
    /// A recording without a mechanism still gets its layout (before the footer is written).
    fn drop(&mut self) {
        let _ = self.send_pending_layout(false);
    }
}
