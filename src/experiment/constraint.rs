//! A limit checked at an answer (tuning, optimisation): its value there, whether it holds,
//! and by how much it misses.

/// One upper limit, `name <= limit`, held against the value found at the answer.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Constraint {
    /// The quantity, with its unit (e.g. `peak_susp_defl_m`).
    pub name: String,
    /// The limit, in the quantity's unit.
    pub limit: f64,
    /// The value at the answer.
    pub value: f64,
    /// Whether `value <= limit` (a non-finite value never holds).
    pub holds: bool,
    /// `value − limit` when it misses, else 0.
    pub miss: f64,
}

impl Constraint {
    /// `name <= limit`, evaluated at `value`.
    pub fn at_most(name: &str, value: f64, limit: f64) -> Self {
        let holds = value.is_finite() && value <= limit;
        Constraint {
            name: name.to_string(),
            limit,
            value,
            holds,
            miss: if holds { 0.0 } else { value - limit },
        }
    }

    /// One line: `peak_susp_defl_m <= 0.001: 0.0241 (misses by 0.0231)`.
    pub fn describe(&self) -> String {
        let v = |x: f64| format!("{x:.4e}");
        if self.holds {
            format!(
                "{} <= {}: {} (holds)",
                self.name,
                v(self.limit),
                v(self.value)
            )
        } else {
            format!(
                "{} <= {}: {} (misses by {}, {:+.1} %)",
                self.name,
                v(self.limit),
                v(self.value),
                v(self.miss),
                100.0 * self.miss / self.limit
            )
        }
    }
}

/// The constraints that miss, described in one line (empty when all hold).
pub fn misses(cs: &[Constraint]) -> Option<String> {
    let m: Vec<String> = cs
        .iter()
        .filter(|c| !c.holds)
        .map(|c| c.describe())
        .collect();
    (!m.is_empty()).then(|| m.join("; "))
}
