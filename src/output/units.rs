//! Units for reading, one decision for the PNGs and the viewer: a signal or key named with
//! its SI unit suffix (`body_z_m`, `tire_force_n`, `roll_rad`) is shown with lengths in mm,
//! angles in degrees and forces in kN; the CSV and JSON keep SI.

/// How a quantity is shown: a readable name, its unit and the factor from its SI value.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// The name in words (`body z`).
    pub name: String,
    /// The shown unit (`mm`), empty for a pure number.
    pub unit: &'static str,
    /// Shown value = SI value × scale.
    pub scale: f64,
    /// The name with the shown unit's suffix (`body_z_mm`): the viewer's entity for it.
    pub key: String,
}

impl Axis {
    /// "name [unit]", or the name alone for a pure number.
    pub fn label(&self) -> String {
        if self.unit.is_empty() {
            self.name.clone()
        } else {
            format!("{} [{}]", self.name, self.unit)
        }
    }
}

/// SI suffix, shown unit, the shown unit's suffix, factor. Longer suffixes first.
const UNITS: [(&str, &str, &str, f64); 24] = [
    ("_deg_per_knm", "°/(kN·m)", "_deg_per_knm", 1.0),
    ("_deg_per_kn", "°/kN", "_deg_per_kn", 1.0),
    ("_mm_per_kn", "mm/kN", "_mm_per_kn", 1.0),
    ("_n_per_mm", "N/mm", "_n_per_mm", 1.0),
    ("_deg_per_m", "°/m", "_deg_per_m", 1.0),
    ("_mps2", "m/s²", "_mps2", 1.0),
    ("_radps2", "°/s²", "_degps2", 180.0 / std::f64::consts::PI),
    ("_radps", "°/s", "_degps", 180.0 / std::f64::consts::PI),
    ("_mps", "m/s", "_mps", 1.0),
    ("_ns_per_m", "N·s/m", "_ns_per_m", 1.0),
    ("_nm_per_rad", "N·m/rad", "_nm_per_rad", 1.0),
    ("_n_per_m", "N/m", "_n_per_m", 1.0),
    ("_mm_per_deg", "mm/°", "_mm_per_deg", 1.0),
    ("_nm", "N·m", "_nm", 1.0),
    ("_n", "kN", "_kn", 1e-3),
    ("_deg", "°", "_deg", 1.0),
    ("_rad", "°", "_deg", 180.0 / std::f64::consts::PI),
    ("_mm", "mm", "_mm", 1.0),
    ("_m", "mm", "_mm", 1e3),
    ("_hz", "Hz", "_hz", 1.0),
    ("_kg", "kg", "_kg", 1.0),
    ("_pct", "%", "_pct", 1.0),
    ("_j", "J", "_j", 1.0),
    ("_s", "s", "_s", 1.0),
];

/// The axis of a signal or key named with its unit suffix (`body_z_m`, `tire_force_n`,
/// `model.wheel_damping_ns_per_m`): lengths in mm, angles in degrees, forces in kN, the rest
/// in SI; a name without a known suffix is a pure number.
pub fn axis_of(signal: &str) -> Axis {
    let key = signal.rsplit('.').next().unwrap_or(signal);
    let (stem, unit, slug, scale) = UNITS
        .iter()
        .find_map(|(suffix, unit, slug, scale)| {
            key.strip_suffix(suffix)
                .filter(|s| !s.is_empty())
                .map(|s| (s, *unit, *slug, *scale))
        })
        .unwrap_or((key, "", "", 1.0));
    Axis {
        name: stem.replace('_', " "),
        unit,
        scale,
        key: format!("{stem}{slug}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_carry_their_units() {
        let a = axis_of("body_z_m");
        assert_eq!((a.name.as_str(), a.unit, a.scale), ("body z", "mm", 1e3));
        assert_eq!(a.key, "body_z_mm");
        assert_eq!(axis_of("body_az_mps2").label(), "body az [m/s²]");
        assert_eq!(
            axis_of("model.wheel_damping_ns_per_m").label(),
            "wheel damping [N·s/m]"
        );
        let f = axis_of("fl_tire_force_n");
        assert_eq!(
            (f.unit, f.scale, f.key.as_str()),
            ("kN", 1e-3, "fl_tire_force_kn")
        );
        assert_eq!(axis_of("roll_rad").unit, "°");
        assert_eq!(axis_of("roll_rad").key, "roll_deg");
        assert_eq!(axis_of("generation").label(), "generation");
        assert_eq!(axis_of("generation").key, "generation");
        assert_eq!(axis_of("time_s").label(), "time [s]");
    }
}
