//! The mechanism's static parts: links with their URDF visuals, hardpoints, tyres, roads.

use super::*;

impl Sink {
    /// The links' URDF visuals (static, in each link's frame) and the design hardpoints, under
    /// `world/<case>/`.
    pub fn mechanism(&self, case: &str, m: &Mechanism, urdf_dir: &Path) -> Result<()> {
        let r = &self.rec;
        let drawn_from_hardpoints = crate::kinematics::linkage::Geometry::from_mechanism(m).is_ok()
            || m.free_chassis().is_some();
        // The URDF's own shapes of a link the linkage draws (arms, upright) go under
        // `<link>/urdf`, hidden by the layout until turned on.
        let mut hidden = Vec::new();
        for (i, l) in m.links.iter().enumerate() {
            if i == m.root {
                continue;
            }
            let is_wheel = m.tires.iter().any(|t| t.link == i);
            let is_chassis = Some(i) == m.rig_chassis() || Some(i) == m.free_chassis();
            if is_wheel {
                self.tyre(case, m, i)?;
            }
            let mut under = format!("world/{case}/{}", l.name);
            if drawn_from_hardpoints && !is_wheel && !is_chassis && !l.visuals.is_empty() {
                under.push_str("/urdf");
                hidden.push(under.clone());
            }
            for (k, v) in l.visuals.iter().enumerate() {
                let path = format!("{under}/visual_{k}");
                let tf = rerun::Transform3D::from_translation_rotation(
                    f3(v.origin.into()),
                    quat_rpy(&v.rot),
                );
                r.log_static(path.as_str(), &tf).map_err(err)?;
                // The chassis faint, so that it hides none of the linkage; the links faint too
                // when the linkage is drawn from its hardpoints (arms as triangles).
                let colour = if is_chassis {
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
        if let Ok(mut p) = self.pending.lock() {
            match p.as_mut() {
                Some(f) => f.hidden.extend(hidden),
                None => {
                    *p = m.tire.as_ref().map(|t| {
                        let c = m.links[t.link].frame_origin;
                        crate::output::blueprint::Framing {
                            wheel: [c.x, c.y, c.z],
                            case: case.to_string(),
                            car: m.free_chassis().map(|ch| m.links[ch].com.into()),
                            plots: Vec::new(),
                            hidden,
                            compare: false,
                            handling: false,
                        }
                    })
                }
            }
        }
        Ok(())
    }

    /// The tyre as a torus in its wheel's frame: outer radius the tyre's, tube radius half
    /// its width (the wheel's cylinder visual, else 0.2 m).
    pub(super) fn tyre(&self, case: &str, m: &Mechanism, wheel: usize) -> Result<()> {
        let (Some(t), Some(j)) = (
            m.tires.iter().find(|t| t.link == wheel),
            m.parent_joint(wheel),
        ) else {
            return Ok(());
        };
        let w = crate::plant::multibody::tyre_width(m, wheel);
        let minor = (0.5 * w).min(0.45 * t.radius);
        let a = m.links[wheel].frame_rot.inverse() * j.axis;
        let (v, n, tri) =
            crate::output::drawing::torus([a.x, a.y, a.z], t.radius - minor, minor, 48, 12);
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
}
