//! What each command logs: a scene's cases (placed, coloured, plotted), live batches, the
//! comparison's ghosts, the kinematics sweep.

use super::*;

impl Sink {
    /// Case `case` is a car that handles: when the layout is framed on it, lay it out with
    /// its top view and handling plots.
    fn handles(&self, case: &str) {
        if let Ok(mut p) = self.pending.lock() {
            if let Some(f) = p.as_mut().filter(|f| f.case == case) {
                f.handling = true;
            }
        }
    }

    /// Remember the order of a scene's cases (named with `prefix`), which sets their colours.
    pub(super) fn register_cases(&self, sc: &crate::scene::Scene, prefix: &str) {
        if let Ok(mut m) = self.case_order.lock() {
            for (k, c) in sc.cases.iter().enumerate() {
                m.insert(format!("{prefix}{}", c.name), k);
            }
        }
        if let Ok(mut m) = self.case_samples.lock() {
            for c in &sc.cases {
                let n = c.sim.steps() / c.sim.decimation() + 1;
                m.insert(format!("{prefix}{}", c.name), n);
            }
        }
    }

    /// The output samples of the whole run of a series' case (`<case>` or `<case>/<model>`),
    /// if its scene was registered.
    fn case_samples(&self, series: &str) -> Option<usize> {
        let m = self.case_samples.lock().ok()?;
        m.get(series)
            .or_else(|| series.rsplit_once('/').and_then(|(c, _)| m.get(c)))
            .copied()
    }

    /// A case's colour (its ghosts', its name's, its attitude box's), `alpha` of 255.
    pub(super) fn case_colour(&self, case: &str, alpha: u8) -> rerun::Color {
        let [r, g, b, _] = self
            .series_style(case)
            .map_or(rerun::Color::from_rgb(120, 200, 255), |s| s.0)
            .to_array();
        rerun::Color::from_unmultiplied_rgba(r, g, b, alpha)
    }

    /// A series' colour and width: its case's colour from the shared palette; a lumped
    /// model's series (`<case>/quarter_car`, `<case>/full_car`) lighter and thinner.
    pub(super) fn series_style(&self, series: &str) -> Option<(rerun::Color, f32)> {
        let m = self.case_order.lock().ok()?;
        let (case, model) = match m.get(series) {
            Some(_) => (series, ""),
            None => series.rsplit_once('/')?,
        };
        let [r, g, b] = crate::output::palette::case(*m.get(case)?);
        let colour = rerun::Color::from_rgb(r, g, b);
        // A lumped model lighter and thinner than the multibody of its case.
        Some(if model == "quarter_car" || model == "full_car" {
            (shade(colour, 1), 1.5)
        } else {
            (colour, 2.0)
        })
    }

    /// Every signal of a record under `plots/<signal>/<series>` on `sim_time`; a series longer
    /// than `2 × decimate::BUCKETS` samples by its buckets' extremes.
    pub fn plots(&self, series: &str, rec: &Record) -> Result<()> {
        let r = &self.rec;
        if rec.time.is_empty() {
            return Ok(());
        }
        let style = self.series_style(series);
        // Samples per plotted bucket: from the case's whole run when it was registered (a
        // live batch is part of it), else from this record.
        let total = self.case_samples(series).unwrap_or(rec.time.len());
        let k = crate::output::decimate::bucket(total);
        // Shown for reading (mm, deg, kN) under the shown unit's name (`susp_defl_mm`).
        let path =
            |name: &str| format!("plots/{}/{series}", crate::output::units::axis_of(name).key);
        let mut styled = false;
        for name in &rec.names {
            let path = path(name);
            if self.once(&format!("series:{path}")) {
                styled = true;
                // A car's corner signal is named by its corner and drawn in a shade of its
                // case's colour (front left the colour itself), so four corners share a plot.
                let corner = crate::model::car::CORNERS
                    .iter()
                    .position(|c| name.starts_with(&format!("{c}_")));
                let label = match corner {
                    Some(k) => format!("{series} {}", crate::model::car::CORNERS[k].to_uppercase()),
                    None => series.to_string(),
                };
                let mut lines = rerun::SeriesLines::new().with_names([label]);
                if let Some((colour, width)) = style {
                    let colour = match corner {
                        Some(k) => shade(colour, k),
                        None => colour,
                    };
                    lines = lines.with_colors([colour]).with_widths([width]);
                }
                r.log_static(path.as_str(), &lines).map_err(err)?;
            }
        }
        if styled {
            // The styles ahead of the samples in the recording (logged rows wait in the
            // batcher, columns do not), so a loading viewer draws each line as it is meant.
            r.flush_blocking().map_err(err)?;
        }
        for (name, col) in rec.names.iter().zip(&rec.columns) {
            let axis = crate::output::units::axis_of(name);
            let path = path(name);
            // A long series is plotted by its buckets' extremes (the CSV keeps every sample).
            let keep = crate::output::decimate::indices(col, k);
            let times =
                rerun::TimeColumn::new_duration_secs("sim_time", keep.iter().map(|&i| rec.time[i]));
            let cols = rerun::Scalars::new(keep.iter().map(|&i| col[i] * axis.scale))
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
            self.top_view(&name, &r.record, &r.frames)?;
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
                    if car.tire.is_some() {
                        self.handles(&name);
                    }
                }
                _ => {}
            }
        }
        self.send_pending_layout(false)?;
        // The mechanisms ahead of the runs' columns in the recording.
        self.rec.flush_blocking().map_err(err)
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
    pub(super) fn place_case(&self, case: &str, i: usize, m: &Mechanism) -> Result<()> {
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
            // Above the body's centre of mass (its frame may be the world's: a corner written
            // from its chassis).
            let o = m.links[ch].com;
            r.log_static(
                format!("world/{case}/name"),
                &rerun::Points3D::new([[o.x as f32, o.y as f32, o.z as f32 + 0.45]])
                    .with_labels([case])
                    .with_colors([self.case_colour(case, 255)])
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
                let link =
                    |l: Option<usize>, what: &str| -> Result<&crate::model::mechanism::Link> {
                        l.map(|l| &mech.links[l]).ok_or_else(|| {
                            Error::usage(format!(
                                "{}: the mechanism has no {what} for the 2-DOF ghost",
                                m.urdf_path.display()
                            ))
                        })
                    };
                // The body's centre of mass, the wheel's centre (its frame's origin).
                let body = link(mech.rig_chassis(), "chassis on a rig")?.com.into();
                let wheel = link(mech.tire.as_ref().map(|t| t.link), "tyre")?
                    .frame_origin
                    .into();
                let every = (visual_dt(sc) / c.sim.dt_s).round() as usize;
                ghosts.insert(c.name.clone(), GhostPlace::Corner(body, wheel, every));
            }
            if let crate::scene::ModelSpec::Car(car) = &c.model {
                let bad = |e: String| Error::usage(format!("{}: {e}", car.car_path.display()));
                let mech = crate::kinematics::car::assemble(&car.spec, &car.front, &car.rear)
                    .map_err(bad)?;
                let dir = car.car_path.parent().unwrap_or(Path::new("."));
                self.mechanism(&c.name, &mech, dir)?;
                self.place_case(&c.name, i, &mech)?;
                if car.tire.is_some() {
                    self.handles(&c.name);
                }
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
                let every = (visual_dt(sc) / c.sim.dt_s).round() as usize;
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
        self.send_pending_layout(true)?;
        self.rec.flush_blocking().map_err(err)?;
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

    /// A comparison's results beside the runs: each case's body-acceleration difference
    /// (multibody − 2-DOF) under `plots/difference/<case>`, and the NRMSE table in
    /// `readout/nrmse`, `appendix` (markdown: `compare --explain`'s ladder) below it.
    pub fn comparison_after(
        &self,
        cmp: &[crate::experiment::compare::CaseComparison],
        appendix: &str,
    ) -> Result<()> {
        let mut table = String::from(
            "**NRMSE, multibody against 2-DOF** (RMS of the difference over the multibody's range)\n\n\
             | case | body acceleration | body displacement | largest gap |\n|---|---|---|---|\n",
        );
        for c in cmp {
            let case = &c.multibody.record.case;
            self.difference(
                case,
                &c.multibody.record,
                &c.quarter_car.record,
                "body_az_mps2",
                "body_az_mps2",
            )?;
            table.push_str(&format!(
                "| {case} | {:.1} % | {:.1} % | {:.2} m/s² at {:.3} s |\n",
                100.0 * c.nrmse_body_az,
                100.0 * c.nrmse_body_z,
                c.worst_gap_mps2,
                c.worst_time_s
            ));
        }
        table.push_str(appendix);
        self.nrmse_table(&table)
    }

    /// [`Sink::comparison_after`] for cars: the vertical-acceleration difference (multibody
    /// − 7-DOF) and every compared signal's NRMSE.
    pub fn car_comparison_after(
        &self,
        cmp: &[crate::experiment::compare::CarComparison],
        appendix: &str,
    ) -> Result<()> {
        let mut table = String::from("**NRMSE, multibody car against 7-DOF**\n\n| case | signal | NRMSE | largest gap |\n|---|---|---|---|\n");
        for c in cmp {
            let case = &c.multibody.record.case;
            let (mb, lumped) = crate::experiment::compare::CAR_SIGNALS[0];
            self.difference(case, &c.multibody.record, &c.full_car.record, mb, lumped)?;
            for g in &c.gaps {
                let axis = crate::output::units::axis_of(&g.signal);
                table.push_str(&format!(
                    "| {case} | {} | {:.1} % | {:.3} {} at {:.3} s |\n",
                    axis.name,
                    100.0 * g.nrmse,
                    g.worst_gap * axis.scale,
                    axis.unit,
                    g.worst_time_s
                ));
            }
        }
        table.push_str(appendix);
        self.nrmse_table(&table)
    }

    /// One case's `a` signal of run `mb` less the `b` signal of run `lumped` (sample by
    /// sample: both share the scene's output times), plotted in the case's colour.
    fn difference(&self, case: &str, mb: &Record, lumped: &Record, a: &str, b: &str) -> Result<()> {
        // As the NRMSE compares them: accelerations as their mean over each interval.
        let (x, y) = (
            crate::experiment::compare::interval_mean(mb, a),
            crate::experiment::compare::interval_mean(lumped, b),
        );
        if x.is_empty() || y.is_empty() {
            return Ok(());
        }
        let mut d = Record::new(case, "difference", Vec::new());
        let n = x.len().min(y.len());
        d.time = mb.time[..n].to_vec();
        d.add_column("difference", x.iter().zip(y).map(|(x, y)| x - y).collect());
        self.plots(case, &d)
    }

    fn nrmse_table(&self, markdown: &str) -> Result<()> {
        self.rec
            .log_static(
                "readout/nrmse",
                &rerun::TextDocument::new(markdown).with_media_type(rerun::MediaType::markdown()),
            )
            .map_err(err)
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
        let ghost = self.case_colour(case, 110);
        for (path, label) in [("body", "2-DOF body"), ("wheel", "2-DOF wheel")] {
            r.log_static(
                format!("world/{case}/ghost_2dof/{path}"),
                &rerun::Boxes3D::update_fields().with_labels([label]),
            )
            .map_err(err)?;
        }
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
        let wz: Vec<&[f64]> = crate::model::car::CORNERS
            .iter()
            .filter_map(|c| rec.get(&format!("{c}_wheel_z_m")))
            .collect();
        let ghost = self.case_colour(case, 90);
        r.log_static(
            format!("world/{case}/ghost_7dof/body"),
            &rerun::Boxes3D::update_fields().with_labels(["7-DOF body"]),
        )
        .map_err(err)?;
        for (k, t) in rec.time.iter().enumerate().step_by(every.max(1)) {
            r.set_duration_secs("sim_time", *t);
            let rot = crate::model::car::attitude(ph[k], th[k], 0.0);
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

    /// A design study's original linkage beside the designed one (drawn by
    /// [`Sink::kinematics`]): its arms, kingpin and tie rod in grey at each travel, on the
    /// same timeline, under `world/kinematics/before`.
    pub fn design_ghost(
        &self,
        sweep: &[(f64, crate::kinematics::linkage::Pose)],
        g: &crate::kinematics::linkage::Geometry,
    ) -> Result<()> {
        let r = &self.rec;
        let grey = rerun::Color::from_rgb(150, 150, 150);
        for (travel, p) in sweep {
            r.set_time_sequence("travel_mm", (travel * 1000.0).round() as i64);
            let c = g.tierod_c + g.rack_axis.unwrap_or_default() * p.rack;
            let lines = [
                vec![f3(g.lca_f.into()), f3(p.lca_u.into()), f3(g.lca_b.into())],
                vec![f3(g.uca_f.into()), f3(p.uca_u.into()), f3(g.uca_b.into())],
                vec![
                    f3(p.lca_u.into()),
                    f3(p.uca_u.into()),
                    f3(p.tierod_u.into()),
                ],
                vec![f3(c.into()), f3(p.tierod_u.into())],
            ];
            r.log(
                "world/kinematics/before",
                &rerun::LineStrips3D::new(lines)
                    .with_colors([grey])
                    .with_radii([0.003])
                    .with_labels(["before", "", "", ""]),
            )
            .map_err(err)?;
        }
        Ok(())
    }

    /// What a kinematics sweep draws once: each part's colour and width (arms blue, upright
    /// grey, tie rod yellow, kingpin axis green, coilover as in a simulation), the tyre in
    /// the wheel's frame, the ground under the design contact patch, and each curve's name.
    fn kinematics_statics(
        &self,
        m: &Mechanism,
        g: &crate::kinematics::linkage::Geometry,
        values: &[(String, Vec<f64>)],
        suffix: &str,
    ) -> Result<()> {
        let r = &self.rec;
        let style = |path: &str, rgb: [u8; 3], radius: f32| {
            r.log_static(
                format!("world/kinematics/{path}"),
                &rerun::LineStrips3D::update_fields()
                    .with_colors([rerun::Color::from_rgb(rgb[0], rgb[1], rgb[2])])
                    .with_radii([radius]),
            )
            .map_err(err)
        };
        style("arms", [60, 100, 170], 0.008)?;
        style("upright", [175, 180, 190], 0.007)?;
        style("tie_rod", [225, 190, 60], 0.006)?;
        style("coilover/coil", [200, 90, 90], 0.006)?;
        style("coilover/damper", [120, 120, 125], 0.016)?;
        style("construction/kingpin_axis", [60, 200, 120], 0.003)?;
        // The tyre: a torus in the wheel's frame (the wheel link's width, else 0.2 m).
        let width = m
            .tire
            .as_ref()
            .map_or(0.2, |t| crate::plant::multibody::tyre_width(m, t.link));
        let minor = (0.5 * width).min(0.45 * g.tire_radius);
        let (v, n, tri) =
            crate::output::drawing::torus(g.spin_axis.into(), g.tire_radius - minor, minor, 48, 12);
        r.log_static(
            "world/kinematics/wheel",
            &rerun::Transform3D::from_translation(f3(g.spindle.into())),
        )
        .map_err(err)?;
        r.log_static(
            "world/kinematics/wheel/tyre",
            &rerun::Mesh3D::new(v)
                .with_vertex_normals(n)
                .with_triangle_indices(tri)
                .with_albedo_factor(rerun::datatypes::Rgba32::from_rgb(45, 45, 50)),
        )
        .map_err(err)?;
        let c = crate::kinematics::linkage::contact_point(&g.spindle, &g.spin_axis, g.tire_radius);
        r.log_static(
            "world/kinematics/ground",
            &rerun::Boxes3D::from_centers_and_half_sizes(
                [[c.x as f32, c.y as f32, c.z as f32 - 0.004]],
                [[0.6, 0.45, 0.004]],
            )
            .with_colors([rerun::Color::from_rgb(110, 110, 105)])
            .with_fill_mode(rerun::FillMode::Solid),
        )
        .map_err(err)?;
        // Each curve named in words, in its quantity's colour (the same in every recording).
        for (name, _) in values {
            let axis = crate::output::units::axis_of(name);
            let [cr, cg, cb] = crate::output::palette::quantity(name);
            r.log_static(
                format!("plots/kinematics/{}", axis.key),
                &rerun::SeriesLines::new()
                    .with_names([format!("{}{suffix}", axis.name)])
                    .with_colors([rerun::Color::from_rgb(cr, cg, cb)])
                    .with_widths([2.0]),
            )
            .map_err(err)?;
        }
        Ok(())
    }

    /// The front-view instant centre, labelled: where it is when within 1.5 m of the contact
    /// patch, else 1.2 m out toward it with an arrow pointing on and its distance in the label.
    fn instant_centre_marker(&self, c: &crate::kinematics::linkage::Construction) -> Result<()> {
        let r = &self.rec;
        let path = "world/kinematics/construction/instant_centre";
        let orange = rerun::Color::from_rgb(255, 150, 40);
        let Some(ic) = c.instant_centre else {
            // Parallel arms: the centre at infinity, nothing to mark.
            return r
                .log(path, &rerun::Points3D::new([[0.0f32; 3]; 0]))
                .map_err(err);
        };
        let d = ic - c.contact;
        // Within the views: the centre itself; else a marker toward it and no arrow.
        let (at, label, arrow) = if d.norm() > 1.5 {
            let at = c.contact + d * (1.2 / d.norm());
            let arrow = (f3(at.into()), f3((d * (0.15 / d.norm())).into()));
            (at, format!("IC {:.2} m →", d.norm()), Some(arrow))
        } else {
            (ic, "IC".to_string(), None)
        };
        r.log(
            path,
            &rerun::Points3D::new([f3(at.into())])
                .with_labels([label])
                .with_colors([orange])
                .with_radii([0.012]),
        )
        .map_err(err)?;
        r.log(
            format!("{path}/arrow"),
            &rerun::Arrows3D::from_vectors(arrow.map(|a| a.1))
                .with_origins(arrow.map(|a| a.0))
                .with_colors([orange]),
        )
        .map_err(err)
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
        let plots = kinematics_plots(values, timeline, &[]);
        self.kinematics_drawn(m, sweep, g, values, timeline, plots, "")
    }

    /// A design study: the moved linkage as a kinematics sweep (its curves named `… after`)
    /// with the original beside it ([`Sink::design_ghost`]), every curve before the move under
    /// `plots/kinematics/<curve>/before`, and each target drawn in its curve's plot as markers
    /// where the search holds it ([`crate::output::design::target_lines`]) under
    /// `…/target_<i>`. Each targeted curve has a plot of its own, first; a target over rack
    /// travel has one on the `rack_mm` timeline (`plots/kinematics_rack/<curve>`, its curves
    /// before and after over the target's rack travel, the wheel at its `at_mm`).
    #[allow(clippy::too_many_arguments)]
    pub fn design(
        &self,
        m: &Mechanism,
        study: &crate::experiment::design::Study,
        o: &crate::experiment::design::Outcome,
        before: &[(f64, crate::kinematics::linkage::Pose)],
        after: &[(f64, crate::kinematics::linkage::Pose)],
        base: &crate::kinematics::linkage::Geometry,
    ) -> Result<()> {
        use crate::kinematics::curves::CurveId;
        use crate::output::units::axis_of;
        let r = &self.rec;
        let values: Vec<(String, Vec<f64>)> = CurveId::ALL
            .iter()
            .enumerate()
            .map(|(i, c)| (c.name().to_string(), o.after.iter().map(|v| v[i]).collect()))
            .collect();
        let mut own: Vec<&str> = Vec::new();
        for t in study.targets.iter().filter(|t| t.rack_mm.is_none()) {
            if !own.contains(&t.curve.name()) {
                own.push(t.curve.name());
            }
        }
        let mut plots = kinematics_plots(&values, "travel_mm", &own);
        // The rack targets' plots, after the travel targets' own.
        let mut racks: Vec<(usize, &crate::experiment::design::Target)> = Vec::new();
        for (i, t) in study.targets.iter().enumerate() {
            if t.rack_mm.is_some() {
                let at = t.at_mm.unwrap_or(0.0);
                let key = format!("kinematics_rack/{}", axis_of(t.curve.name()).key);
                if !plots.iter().any(|p| p.1 == [key.clone()]) {
                    plots.insert(
                        own.len() + racks.len(),
                        (
                            format!(
                                "{} against rack travel (mm), wheel at {at:+.0} mm: before, after and target (timeline rack_mm)",
                                curve_title(t.curve.name())
                            ),
                            vec![key],
                        ),
                    );
                }
                racks.push((i, t));
            }
        }
        self.kinematics_drawn(m, after, &o.geometry, &values, "travel_mm", plots, " after")?;
        // Every curve before the move, beside the moved one.
        for (ci, c) in CurveId::ALL.iter().enumerate() {
            let axis = axis_of(c.name());
            let rows: Vec<(f64, f64)> = o
                .travel_m
                .iter()
                .zip(&o.before)
                .map(|(t, v)| (t * 1e3, v[ci]))
                .collect();
            self.curve_before(
                &format!("plots/kinematics/{}/before", axis.key),
                c.name(),
                &rows,
                "travel_mm",
            )?;
        }
        // Each travel target in its curve's plot.
        let xs_mm: Vec<f64> = o.travel_m.iter().map(|t| t * 1e3).collect();
        for (i, t) in study.targets.iter().enumerate() {
            if t.rack_mm.is_some() {
                continue;
            }
            let ci = CurveId::ALL.iter().position(|c| *c == t.curve).unwrap_or(0);
            let curve: Vec<f64> = o.after.iter().map(|v| v[ci]).collect();
            let axis = axis_of(t.curve.name());
            for l in crate::output::design::target_lines(i, t, &xs_mm, &curve) {
                self.target_markers(
                    &format!("plots/kinematics/{}/{}", axis.key, l.key),
                    &l,
                    axis.scale,
                    "travel_mm",
                )?;
            }
        }
        // Each rack target: its curve before and after over its rack travel, and the target.
        for (i, t) in racks {
            let (a, b) = t.rack_mm.unwrap_or((0.0, 0.0));
            let xs_mm = crate::kinematics::grid(a, b, study.points);
            let wheel_m = t.at_mm.unwrap_or(0.0) * 1e-3;
            let ci = CurveId::ALL.iter().position(|c| *c == t.curve).unwrap_or(0);
            let over_rack = |g: &crate::kinematics::linkage::Geometry| -> Result<Vec<f64>> {
                let bad = |e: String| Error::usage(format!("{}: {e}", study.urdf.display()));
                let mut sv = crate::kinematics::linkage::Solver::new(g.clone());
                xs_mm
                    .iter()
                    .map(|x| {
                        sv.set_rack(x * 1e-3).map_err(bad)?;
                        let p = sv.solve_travel(wheel_m).map_err(bad)?;
                        Ok(crate::kinematics::curves::values(g, &p)[ci])
                    })
                    .collect()
            };
            let (was, now) = (over_rack(base)?, over_rack(&o.geometry)?);
            let axis = axis_of(t.curve.name());
            let path = format!("plots/kinematics_rack/{}", axis.key);
            if self.once(&format!("series:{path}")) {
                let [cr, cg, cb] = crate::output::palette::quantity(t.curve.name());
                r.log_static(
                    path.as_str(),
                    &rerun::SeriesLines::new()
                        .with_names([format!("{} after", axis.name)])
                        .with_colors([rerun::Color::from_rgb(cr, cg, cb)])
                        .with_widths([2.0]),
                )
                .map_err(err)?;
                for (x, v) in xs_mm.iter().zip(&now) {
                    r.set_time_sequence("rack_mm", x.round() as i64);
                    r.log(path.as_str(), &rerun::Scalars::single(v * axis.scale))
                        .map_err(err)?;
                }
                let rows: Vec<(f64, f64)> = xs_mm.iter().copied().zip(was).collect();
                self.curve_before(&format!("{path}/before"), t.curve.name(), &rows, "rack_mm")?;
            }
            for l in crate::output::design::target_lines(i, t, &xs_mm, &now) {
                self.target_markers(&format!("{path}/{}", l.key), &l, axis.scale, "rack_mm")?;
            }
        }
        self.design_ghost(before, base)
    }

    /// A curve before a change, `rows` (x mm on `timeline`, value in the curve's units), at
    /// `path`: named `… before`, in its quantity's colour faded toward grey, thinner.
    fn curve_before(
        &self,
        path: &str,
        name: &str,
        rows: &[(f64, f64)],
        timeline: &'static str,
    ) -> Result<()> {
        let r = &self.rec;
        let axis = crate::output::units::axis_of(name);
        let [cr, cg, cb] = crate::output::palette::before(crate::output::palette::quantity(name));
        r.log_static(
            path,
            &rerun::SeriesLines::new()
                .with_names([format!("{} before", axis.name)])
                .with_colors([rerun::Color::from_rgb(cr, cg, cb)])
                .with_widths([1.5]),
        )
        .map_err(err)?;
        for (x, v) in rows {
            r.set_time_sequence(timeline, x.round() as i64);
            r.log(path, &rerun::Scalars::single(v * axis.scale))
                .map_err(err)?;
        }
        Ok(())
    }

    /// A target's points as markers at `path` (values times `scale`, the plot's unit).
    fn target_markers(
        &self,
        path: &str,
        l: &crate::output::design::TargetLine,
        scale: f64,
        timeline: &'static str,
    ) -> Result<()> {
        let r = &self.rec;
        let [cr, cg, cb] = crate::output::palette::TARGET;
        r.log_static(
            path,
            &rerun::SeriesPoints::new()
                .with_names([l.name.clone()])
                .with_colors([rerun::Color::from_rgb(cr, cg, cb)])
                .with_markers([rerun::components::MarkerShape::Circle])
                // One point (a value at one travel) larger than a line's.
                .with_marker_sizes([if l.points.len() == 1 { 6.0 } else { 3.0 }]),
        )
        .map_err(err)?;
        for (x, v) in &l.points {
            r.set_time_sequence(timeline, x.round() as i64);
            r.log(path, &rerun::Scalars::single(v * scale))
                .map_err(err)?;
        }
        Ok(())
    }

    /// [`Sink::kinematics`] with its plots given (`plots`: title and entities under `plots/`)
    /// and `suffix` after each curve's name.
    #[allow(clippy::too_many_arguments)]
    fn kinematics_drawn(
        &self,
        m: &Mechanism,
        sweep: &[(f64, crate::kinematics::linkage::Pose)],
        g: &crate::kinematics::linkage::Geometry,
        values: &[(String, Vec<f64>)],
        timeline: &'static str,
        plots: Vec<(String, Vec<String>)>,
        suffix: &str,
    ) -> Result<()> {
        let r = &self.rec;
        let what = if timeline.starts_with("rack") {
            "rack travel"
        } else {
            "travel"
        };
        self.layout(Some(&crate::output::blueprint::Framing {
            wheel: g.spindle.into(),
            case: "kinematics".into(),
            car: None,
            plots,
            hidden: Vec::new(),
            compare: false,
            handling: false,
        }))?;
        let p3 = |v: &nalgebra::Vector3<f64>| f3((*v).into());
        self.kinematics_statics(m, g, values, suffix)?;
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
            self.instant_centre_marker(&c)?;
            // The wheel (its tyre logged once in the wheel's frame) moved with the upright, the
            // coilover from its chassis mount to its arm end.
            r.log(
                "world/kinematics/wheel",
                &rerun::Transform3D::from_translation_rotation(p3(&p.spindle), quat_rpy(&p.rot)),
            )
            .map_err(err)?;
            if let (Some((top, design_a)), Some(a)) = (g.spring, p.spring_a) {
                let design_m = (top - design_a).norm();
                let (top, a): ([f64; 3], [f64; 3]) = (top.into(), a.into());
                let (body, rod) = crate::output::drawing::damper(a, top, design_m);
                r.log(
                    "world/kinematics/coilover/coil",
                    &rerun::LineStrips3D::new([crate::output::drawing::coil(a, top)]),
                )
                .map_err(err)?;
                r.log(
                    "world/kinematics/coilover/damper",
                    &rerun::LineStrips3D::new([body.to_vec(), rod.to_vec()]),
                )
                .map_err(err)?;
            }
            r.log(
                "world/kinematics/construction/kingpin_axis",
                &rerun::LineStrips3D::new([[p3(&c.uca_u), p3(&c.lca_u), p3(&c.kingpin_ground)]]),
            )
            .map_err(err)?;
            let lines: Vec<String> = values
                .iter()
                .filter(|(k, _)| {
                    [
                        "camber_deg",
                        "toe_deg",
                        "steer_deg",
                        "caster_deg",
                        "kpi_deg",
                        "roll_centre_z_m",
                        "scrub_radius_m",
                        "spring_motion_ratio",
                        "rack_ratio_mm_per_deg",
                    ]
                    .contains(&k.as_str())
                })
                .map(|(k, v)| readout_line(k, v[i]))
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
                    // Labels on hover: shown, they pile onto each other and the tyre.
                    .with_labels({
                        use crate::model::mechanism::HardpointId as H;
                        [H::LcaU, H::UcaU, H::TierodU, H::Spindle].map(H::name)
                    })
                    .with_show_labels(false)
                    .with_radii([0.01]),
            )
            .map_err(err)?;
            let arms = [
                [f3(g.lca_f.into()), f3(p.lca_u.into()), f3(g.lca_b.into())],
                [f3(g.uca_f.into()), f3(p.uca_u.into()), f3(g.uca_b.into())],
            ];
            r.log("world/kinematics/arms", &rerun::LineStrips3D::new(arms))
                .map_err(err)?;
            r.log(
                "world/kinematics/upright",
                &rerun::LineStrips3D::new([[
                    p3(&p.lca_u),
                    p3(&p.uca_u),
                    p3(&p.tierod_u),
                    p3(&p.lca_u),
                ]]),
            )
            .map_err(err)?;
            r.log(
                "world/kinematics/tie_rod",
                &rerun::LineStrips3D::new([[
                    f3((g.tierod_c + g.rack_axis.unwrap_or_default() * p.rack).into()),
                    f3(p.tierod_u.into()),
                ]]),
            )
            .map_err(err)?;
            for (name, vals) in values {
                let axis = crate::output::units::axis_of(name);
                r.log(
                    format!("plots/kinematics/{}", axis.key),
                    &rerun::Scalars::single(vals[i] * axis.scale),
                )
                .map_err(err)?;
            }
        }
        Ok(())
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
        self.sink.top_view(&name, part, frames)?;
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
                self.sink.top_view(case, part, frames)?;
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

/// A kinematic curve's plot title: its name in words, sign and shown unit.
fn curve_title(name: &str) -> String {
    match name {
        "camber_deg" => "camber (deg, + top out)".into(),
        "toe_deg" => "toe (deg, + in)".into(),
        "steer_deg" => "steer (deg, + left)".into(),
        "caster_deg" => "caster (deg)".into(),
        "kpi_deg" => "kingpin inclination (deg)".into(),
        "scrub_radius_m" => "scrub radius (mm)".into(),
        "caster_trail_m" => "caster trail (mm)".into(),
        "roll_centre_z_m" => "roll-centre height (mm)".into(),
        "spring_motion_ratio" => "spring motion ratio".into(),
        "rack_ratio_mm_per_deg" => "rack ratio (mm/deg)".into(),
        other => {
            let a = crate::output::units::axis_of(other);
            if a.unit.is_empty() {
                a.name
            } else {
                format!("{} ({})", a.name, a.unit)
            }
        }
    }
}

/// The plots of a kinematics recording (title, entities under `plots/`) for the curves in
/// `values`: first a plot of its own for each curve of `own` (a design study's targeted
/// curves: before, after and target), then the sweep's usual panels without those — curves
/// of one unit share a plot (titled with its signs), a panel left with one curve titled as
/// that curve.
fn kinematics_plots(
    values: &[(String, Vec<f64>)],
    timeline: &str,
    own: &[&str],
) -> Vec<(String, Vec<String>)> {
    let (what, wanted): (&str, &[(&[&str], &str)]) = if timeline.starts_with("rack") {
        (
            "rack travel",
            &[
                (&["steer_deg"], "steer (deg, + left)"),
                (&["toe_deg"], "toe (deg, + in)"),
                (&["camber_deg"], "camber (deg, + top out)"),
                (&["rack_ratio_mm_per_deg"], "rack ratio (mm/deg)"),
            ],
        )
    } else {
        (
            "travel",
            &[
                (
                    &["camber_deg", "toe_deg"],
                    "camber (+ top out) and toe (+ in) (deg)",
                ),
                (
                    &["caster_deg", "kpi_deg"],
                    "caster and kingpin inclination (deg)",
                ),
                (
                    &["scrub_radius_m", "caster_trail_m"],
                    "scrub radius and caster trail (mm)",
                ),
                (&["roll_centre_z_m"], "roll-centre height (mm)"),
                (&["spring_motion_ratio"], "spring motion ratio"),
            ],
        )
    };
    let has = |k: &str| values.iter().any(|(n, _)| n == k);
    let entity = |k: &str| format!("kinematics/{}", crate::output::units::axis_of(k).key);
    let mut plots: Vec<(String, Vec<String>)> = own
        .iter()
        .filter(|k| has(k))
        .map(|k| {
            (
                format!(
                    "{}: before, after and target against {what} (mm)",
                    curve_title(k)
                ),
                vec![entity(k)],
            )
        })
        .collect();
    for (keys, title) in wanted {
        let left: Vec<&str> = keys
            .iter()
            .copied()
            .filter(|k| has(k) && !own.contains(k))
            .collect();
        let title = match left.as_slice() {
            [] => continue,
            [one] if keys.len() > 1 => curve_title(one),
            _ => title.to_string(),
        };
        plots.push((
            format!("{title} against {what} (mm)"),
            left.iter().map(|k| entity(k)).collect(),
        ));
    }
    plots
}

/// One readout line for a curve's value: its name in words, the value rounded in its shown
/// unit ([`crate::output::units`]: lengths in mm), no markdown in the name.
fn readout_line(name: &str, v: f64) -> String {
    let axis = crate::output::units::axis_of(name);
    let label = match name {
        "kpi_deg" => "kingpin inclination",
        "roll_centre_z_m" => "roll-centre height",
        _ => axis.name.as_str(),
    };
    let unit = match axis.unit {
        "" | "°" => axis.unit.to_string(),
        u => format!(" {u}"),
    };
    let x = v * axis.scale;
    // Rounded to 0.001 of its unit: a curve the design fixes reads 0, not 1.6e-15.
    let x = (x * 1e3).round() / 1e3;
    let x = if x == 0.0 { 0.0 } else { x };
    format!("- {label}: {x:.3}{unit}")
}

/// Corner `k`'s shade of a case colour (`model::car::CORNERS` order: fl the colour itself, fr
/// 45 % toward white, rl 45 % toward black, rr 70 % toward white), so a car's corners are told
/// apart in one plot while their case stays recognisable.
fn shade(c: rerun::Color, k: usize) -> rerun::Color {
    let [r, g, b, _] = c.to_array();
    let (toward, t) = match k {
        0 => (0.0, 0.0),
        1 => (255.0, 0.45),
        2 => (0.0, 0.45),
        _ => (255.0, 0.7),
    };
    let mix = |v: u8| (f64::from(v) + (toward - f64::from(v)) * t).round() as u8;
    rerun::Color::from_rgb(mix(r), mix(g), mix(b))
}
