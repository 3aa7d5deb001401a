//! The per-frame drawing of a moving corner or car: links, force lines, arms, construction
//! lines, tyre contact and road, each entity one columnar chunk on `sim_time`.

use super::*;

impl Sink {
    /// The moving corner: link transforms, force lines, tyre contact and post on `sim_time`,
    /// each entity sent as one columnar chunk.
    pub fn frames(&self, case: &str, frames: &[(f64, Frame3d)]) -> Result<()> {
        let r = &self.rec;
        let Some((_, first)) = frames.first() else {
            return Ok(());
        };
        let times = || self.time_column(frames.iter().map(|f| f.0));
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
        if !first.bushings.is_empty() {
            self.bushings(case, frames)?;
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
        if first.body.is_some() {
            self.attitude(case, frames)?;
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
    pub(super) fn force_line(
        &self,
        case: &str,
        name: &str,
        k: usize,
        kind: crate::plant::LineKind,
        frames: &[(f64, Frame3d)],
    ) -> Result<()> {
        use crate::output::drawing;
        use crate::plant::LineKind;
        let r = &self.rec;
        let n = frames.len();
        let times = || self.time_column(frames.iter().map(|f| f.0));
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
                    drawing::coil(b, t)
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
    pub(super) fn arms(&self, case: &str, frames: &[(f64, Frame3d)]) -> Result<()> {
        let r = &self.rec;
        let n = frames.len();
        let times = || self.time_column(frames.iter().map(|f| f.0));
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
        let first_time = self.once(&format!("arms:{case}"));
        let style = first_time.then_some((rerun::Color::from_rgb(60, 100, 170), 0.008));
        send_strips(r, &path("edges"), times(), edges, 3, style)?;
        if first_time {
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
            let at = self.time_column(at);
            send_strips(r, &path("wheel_path"), at, strips, 1, None)?;
        }
        Ok(())
    }

    /// The construction lines at every frame under `world/<case>/construction/`: the arm lines
    /// extended to the instant centre (front view), the line from the contact patch through it
    /// to the roll centre, the two centres labelled, and the kingpin axis extended to the
    /// ground.
    pub(super) fn construction(&self, case: &str, frames: &[(f64, Frame3d)]) -> Result<()> {
        let r = &self.rec;
        let times = || self.time_column(frames.iter().map(|f| f.0));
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
        // A car's corner labels its centres with its name (`FL IC`).
        let corner = case
            .rsplit('/')
            .next()
            .filter(|c| crate::model::car::CORNERS.contains(c))
            .map(|c| format!("{} ", c.to_uppercase()))
            .unwrap_or_default();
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
        let arms = arms.into_iter().flatten().collect();
        let style = first_time.then_some((orange, 0.004));
        send_strips(r, &path("arm_lines"), times(), arms, 2, style)?;
        let rc_lines: Vec<Vec<[f32; 3]>> = cons
            .iter()
            .map(|c| match &c.roll_centre {
                Some(rc) => vec![p3(&c.contact), p3(rc)],
                None => vec![p3(&c.contact), p3(&c.contact)],
            })
            .collect();
        let style = first_time.then_some((rerun::Color::from_rgb(230, 80, 200), 0.002));
        send_strips(r, &path("roll_centre_line"), times(), rc_lines, 1, style)?;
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
                        .with_labels([format!("{corner}{label}")])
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
        let cyan = rerun::Color::from_rgb(60, 200, 230);
        let style = first_time.then_some((cyan, 0.003));
        send_strips(r, &path("side_view"), times(), side, 3, style)?;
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
        let style = first_time.then_some((cyan, 0.004));
        send_strips(r, &path("scrub_trail"), times(), ground, 1, style)?;
        let marks: Vec<[f32; 3]> = cons.iter().map(|c| p3(&c.kingpin_ground)).collect();
        let cols = rerun::Points3D::new(marks)
            .with_radii(vec![0.006f32; n])
            .columns_of_unit_batches()
            .map_err(err)?;
        r.send_columns(path("kingpin_ground"), [times()], cols)
            .map_err(err)?;
        if first_time {
            // Labels on hover (the values are in the readout).
            for (e, label) in [
                ("side_instant_centre", "SVIC"),
                ("kingpin_ground", "kingpin at ground"),
            ] {
                r.log_static(
                    path(e),
                    &rerun::Points3D::update_fields()
                        .with_colors([cyan])
                        .with_labels([format!("{corner}{label}")])
                        .with_show_labels(false),
                )
                .map_err(err)?;
            }
        }
        let kp: Vec<Vec<[f32; 3]>> = cons
            .iter()
            .map(|c| vec![p3(&c.uca_u), p3(&c.lca_u), p3(&c.kingpin_ground)])
            .collect();
        let style = first_time.then_some((rerun::Color::from_rgb(60, 200, 120), 0.002));
        send_strips(r, &path("kingpin_axis"), times(), kp, 1, style)
    }
}

/// How much a bushing's drawn deflection is magnified (its entity says so).
pub const BUSHING_GAIN: f64 = 100.0;

impl Sink {
    /// Each bushing's deflection, magnified [`BUSHING_GAIN`] times: a line from its centre on
    /// its first link to where its second link carries it, under
    /// `world/<case>/bushing_deflection_x100/<name>`.
    fn bushings(&self, case: &str, frames: &[(f64, Frame3d)]) -> Result<()> {
        let Some((_, first)) = frames.first() else {
            return Ok(());
        };
        let times = || self.time_column(frames.iter().map(|f| f.0));
        for (k, (name, ..)) in first.bushings.iter().enumerate() {
            let strips: Vec<Vec<[f32; 3]>> = frames
                .iter()
                .map(|f| {
                    let (_, a, b) = &f.1.bushings[k];
                    let tip = [0, 1, 2].map(|i| a[i] + BUSHING_GAIN * (b[i] - a[i]));
                    vec![f3(*a), f3(tip)]
                })
                .collect();
            let path = format!(
                "world/{case}/bushing_deflection_x{}/{name}",
                BUSHING_GAIN as i64
            );
            let style = Some((rerun::Color::from_rgb(250, 200, 30), 0.004));
            send_strips(&self.rec, &path, times(), strips, 1, style)?;
        }
        Ok(())
    }
}

impl Sink {
    /// A car's body under `attitude/<case>/` with its roll and pitch ×
    /// [`crate::output::blueprint::ATTITUDE_GAIN`] about its centre of gravity (heave as it is),
    /// a strut from each tyre patch up to the box above it, and the ground.
    fn attitude(&self, case: &str, frames: &[(f64, Frame3d)]) -> Result<()> {
        let r = &self.rec;
        let gain = crate::output::blueprint::ATTITUDE_GAIN;
        let bodies: Vec<crate::plant::BodyAttitude> =
            frames.iter().filter_map(|f| f.1.body).collect();
        if bodies.len() != frames.len() {
            return Ok(());
        }
        let times = || self.time_column(frames.iter().map(|f| f.0));
        let path = |p: &str| format!("attitude/{case}/{p}");
        let pose = |b: &crate::plant::BodyAttitude| {
            let rot = crate::model::car::attitude(gain * b.roll_rad, gain * b.pitch_rad, 0.0);
            let cg = nalgebra::Vector3::from(b.cg0) + nalgebra::Vector3::new(0.0, 0.0, b.heave_m);
            (rot, cg)
        };
        let (centres, quats): (Vec<[f32; 3]>, Vec<rerun::Quaternion>) = bodies
            .iter()
            .map(|b| {
                let (rot, cg) = pose(b);
                let c = cg + rot * nalgebra::Vector3::from(b.offset_m);
                (f3(c.into()), quat_rpy(&rot))
            })
            .unzip();
        let cols = rerun::Boxes3D::update_fields()
            .with_centers(centres)
            .with_quaternions(quats)
            .columns_of_unit_batches()
            .map_err(err)?;
        r.send_columns(path("body"), [times()], cols).map_err(err)?;
        // Each patch up to the box's underside above it (in the body's frame, turned).
        let struts: Vec<Vec<[f32; 3]>> = frames
            .iter()
            .zip(&bodies)
            .flat_map(|(f, b)| {
                let (rot, cg) = pose(b);
                f.1.corners
                    .iter()
                    .map(|(_, c)| {
                        let p = c.patch.map_or([0.0; 3], |p| p.0);
                        let local =
                            nalgebra::Vector3::new(p[0] - b.cg0[0], p[1] - b.cg0[1], -b.half_m[2]);
                        vec![f3(p), f3((cg + rot * local).into())]
                    })
                    .collect::<Vec<_>>()
            })
            .collect();
        let per_frame = frames.first().map_or(0, |f| f.1.corners.len());
        let first_time = self.once(&format!("attitude:{case}"));
        let style = first_time.then_some((rerun::Color::from_rgb(230, 230, 235), 0.012));
        send_strips(r, &path("struts"), times(), struts, per_frame, style)?;
        if first_time {
            let b = &bodies[0];
            let colour = self.case_colour(case, 170);
            r.log_static(
                path("body"),
                &rerun::Boxes3D::update_fields()
                    .with_half_sizes([f3(b.half_m)])
                    .with_colors([colour])
                    .with_fill_mode(rerun::FillMode::Solid)
                    .with_labels([format!("{case}: roll and pitch ×{gain:.0}")])
                    .with_show_labels(false),
            )
            .map_err(err)?;
            let c = nalgebra::Vector3::from(b.cg0) + nalgebra::Vector3::from(b.offset_m);
            r.log_static(
                path("ground"),
                &rerun::Boxes3D::from_centers_and_half_sizes(
                    [[c.x as f32, c.y as f32, -0.005]],
                    [[b.half_m[0] as f32 + 0.6, b.half_m[1] as f32 + 0.6, 0.005]],
                )
                .with_colors([rerun::Color::from_rgb(95, 95, 90)])
                .with_fill_mode(rerun::FillMode::Solid),
            )
            .map_err(err)?;
        }
        Ok(())
    }
}

/// Line strips sent to `entity` as one columnar chunk on `time`, `per_frame` strips at each
/// time; with `style` (colour, radius m) that style logged as static.
pub(super) fn send_strips(
    r: &RecordingStream,
    entity: &str,
    time: rerun::TimeColumn,
    strips: Vec<Vec<[f32; 3]>>,
    per_frame: usize,
    style: Option<(rerun::Color, f32)>,
) -> Result<()> {
    let frames = strips.len() / per_frame.max(1);
    let cols = rerun::LineStrips3D::update_fields()
        .with_strips(strips)
        .columns(vec![per_frame; frames])
        .map_err(err)?;
    r.send_columns(entity, [time], cols).map_err(err)?;
    if let Some((colour, radius)) = style {
        r.log_static(
            entity,
            &rerun::LineStrips3D::update_fields()
                .with_colors([colour])
                .with_radii([radius]),
        )
        .map_err(err)?;
    }
    Ok(())
}
