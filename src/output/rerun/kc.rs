//! The K&C rig's recording: the mechanism on its pads stepping through the bump sweep and the
//! load sweeps on a `kc_step` sequence, each tyre's pad force and load as an arrow, each
//! bushing's deflection magnified, and each wheel's steer, camber and wheel-centre motion
//! plotted against the step.

use super::*;

impl Sink {
    /// Log the K&C recording of a mechanism (its URDF's folder for meshes).
    pub fn kc(
        &self,
        m: &Mechanism,
        steps: &[crate::experiment::kc::Step],
        urdf_dir: &Path,
    ) -> Result<()> {
        let case = "kc";
        let plot = |q: &str| format!("kc/{q}");
        let plots = vec![
            (
                "steer (deg, + left) by step".to_string(),
                vec![plot("steer_deg")],
            ),
            (
                "camber (deg, + top out) by step".to_string(),
                vec![plot("camber_deg")],
            ),
            (
                "wheel centre recession (mm, + rearward) by step".to_string(),
                vec![plot("recession_mm")],
            ),
            (
                "the step's travel (mm) or load (kN, kN·m)".to_string(),
                vec![plot("load")],
            ),
        ];
        let wheel = steps
            .first()
            .and_then(|s| {
                s.frame
                    .contact
                    .or(s.frame.corners.first().and_then(|c| c.1.contact))
            })
            .map_or([0.0, 0.7, 0.3], |c| [c.0[0], c.0[1], c.0[2] + 0.3]);
        self.layout(Some(&crate::output::blueprint::Framing {
            wheel,
            case: case.into(),
            car: m.free_chassis().map(|c| m.links[c].frame_origin.into()),
            plots,
            hidden: Vec::new(),
            compare: false,
            handling: false,
        }))?;
        self.mechanism(case, m, urdf_dir)?;
        self.on_steps("kc_step");
        let frames: Vec<(f64, Frame3d)> = steps
            .iter()
            .enumerate()
            .map(|(i, s)| (i as f64, s.frame.clone()))
            .collect();
        self.frames(case, &frames)?;
        let r = &self.rec;
        for (i, s) in steps.iter().enumerate() {
            r.set_time_sequence("kc_step", i as i64);
            let shown = match s.test {
                "bump" => s.value * 1e3,
                _ => s.value * 1e-3,
            };
            r.log(
                format!("plots/kc/load/{}", s.test),
                &rerun::Scalars::single(shown),
            )
            .map_err(err)?;
            let mut text = vec![format!(
                "**{}** {}",
                s.test,
                match s.test {
                    "bump" => format!("{:+.1} mm of travel", s.value * 1e3),
                    "aligning" => format!("{:+.3} kN·m", s.value * 1e-3),
                    _ => format!("{:+.2} kN on every tyre", s.value * 1e-3),
                }
            )];
            for (name, w) in &s.wheels {
                for (q, v) in [
                    ("steer_deg", w.steer_deg),
                    ("camber_deg", w.camber_deg),
                    ("recession_mm", -w.dx_m * 1e3),
                ] {
                    r.log(format!("plots/kc/{q}/{name}"), &rerun::Scalars::single(v))
                        .map_err(err)?;
                }
                text.push(format!(
                    "- {name}: steer {:+.4} deg, camber {:+.4} deg, recession {:+.3} mm, pad {:.0} N",
                    w.steer_deg,
                    w.camber_deg,
                    -w.dx_m * 1e3,
                    w.pad_n
                ));
            }
            text.push(format!(
                "\nbushing deflections drawn x{}",
                super::frames::BUSHING_GAIN as i64
            ));
            r.log(
                "readout/kc",
                &rerun::TextDocument::new(text.join("\n"))
                    .with_media_type(rerun::MediaType::markdown()),
            )
            .map_err(err)?;
        }
        Ok(())
    }
}
