//! A force law against a deflection or a velocity: a rate or a table (springs, stops,
//! dampers, bushings).

/// A force against a deflection or a velocity: a rate, or a table of (x, F) points joined by
/// straight lines (x increasing, F not decreasing), extended past its last point along its
/// last segment. Units follow the use: m and N for springs and stops, m/s and N for dampers.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Curve {
    Rate(f64),
    Table(Vec<(f64, f64)>),
}

impl Curve {
    /// The force at `x` ≥ 0.
    pub fn force(&self, x: f64) -> f64 {
        match self {
            Curve::Rate(k) => k * x,
            Curve::Table(t) => {
                let i = t.partition_point(|p| p.0 <= x).clamp(1, t.len() - 1);
                let ((x0, f0), (x1, f1)) = (t[i - 1], t[i]);
                f0 + (f1 - f0) / (x1 - x0) * (x - x0)
            }
        }
    }

    /// The work ∫₀ˣ F dx, J (the potential of a spring-like curve).
    pub fn energy(&self, x: f64) -> f64 {
        match self {
            Curve::Rate(k) => 0.5 * k * x * x,
            Curve::Table(t) => {
                // Exact for the piecewise-linear curve, from 0 (F(0) from the table's line).
                let mut e = 0.0;
                let mut a = 0.0;
                let mut pts: Vec<f64> = t
                    .iter()
                    .map(|p| p.0)
                    .filter(|&v| v > 0.0 && v < x)
                    .collect();
                pts.push(x);
                for b in pts {
                    e += 0.5 * (self.force(a) + self.force(b)) * (b - a);
                    a = b;
                }
                e
            }
        }
    }

    /// The smallest `x` ≥ 0 at which the force reaches `f`, or `None` when it never does.
    pub fn inverse(&self, f: f64) -> Option<f64> {
        match self {
            Curve::Rate(k) => (*k > 0.0 && f >= 0.0).then(|| f / k),
            Curve::Table(t) => {
                if f < t[0].1 {
                    return None;
                }
                let i = t
                    .windows(2)
                    .position(|w| w[1].1 >= f)
                    .map_or(t.len() - 1, |i| i + 1);
                let ((x0, f0), (x1, f1)) = (t[i - 1], t[i]);
                (f1 > f0).then(|| x0 + (f - f0) * (x1 - x0) / (f1 - f0))
            }
        }
    }

    /// The steepest slope anywhere on the curve (the stiffest it gets), N/m or N·s/m.
    pub fn steepest(&self) -> f64 {
        match self {
            Curve::Rate(k) => *k,
            Curve::Table(t) => t
                .windows(2)
                .map(|w| (w[1].1 - w[0].1) / (w[1].0 - w[0].0))
                .fold(0.0, f64::max),
        }
    }

    /// The slope at `x` ≥ 0 (a rate, N/m or N·s/m).
    pub fn slope(&self, x: f64) -> f64 {
        match self {
            Curve::Rate(k) => *k,
            Curve::Table(t) => {
                let i = t.partition_point(|p| p.0 <= x).clamp(1, t.len() - 1);
                (t[i].1 - t[i - 1].1) / (t[i].0 - t[i - 1].0)
            }
        }
    }
}
