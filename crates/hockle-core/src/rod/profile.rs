//! A scalar property along the arc length: constant or a piecewise-linear table in s.

use serde::{Deserialize, Serialize};

/// A scalar rod property as a function of arc length `s` (m).
///
/// Either one constant value, or a piecewise-linear table of `(s, value)` points with `s`
/// strictly increasing; outside the table the end values are held.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Profile {
    /// The same value at every `s`.
    Constant(f64),
    /// Piecewise-linear interpolation between `(s, value)` points.
    Table(Vec<[f64; 2]>),
}

impl Profile {
    /// The value at arc length `s` (m).
    pub fn at(&self, s: f64) -> f64 {
        match self {
            Profile::Constant(v) => *v,
            Profile::Table(points) => {
                let Some(first) = points.first() else {
                    return f64::NAN;
                };
                if s <= first[0] {
                    return first[1];
                }
                for pair in points.windows(2) {
                    let (a, b) = (pair[0], pair[1]);
                    if s <= b[0] {
                        let w = (s - a[0]) / (b[0] - a[0]);
                        return a[1] + w * (b[1] - a[1]);
                    }
                }
                points[points.len() - 1][1]
            }
        }
    }

    /// Checks the profile: finite numbers, increasing `s`, and (if `positive`) values > 0.
    /// Returns the reason on failure.
    pub fn check(&self, positive: bool) -> Result<(), String> {
        let values: Vec<f64> = match self {
            Profile::Constant(v) => vec![*v],
            Profile::Table(points) => {
                if points.is_empty() {
                    return Err("the table is empty".into());
                }
                for p in points {
                    if !p[0].is_finite() || !p[1].is_finite() {
                        return Err(format!("non-finite entry [{}, {}]", p[0], p[1]));
                    }
                }
                for pair in points.windows(2) {
                    if pair[1][0] <= pair[0][0] {
                        return Err(format!(
                            "s must increase strictly (found {} after {})",
                            pair[1][0], pair[0][0]
                        ));
                    }
                }
                points.iter().map(|p| p[1]).collect()
            }
        };
        for v in values {
            if !v.is_finite() {
                return Err(format!("value {v} is not finite"));
            }
            if positive && v <= 0.0 {
                return Err(format!("value {v} must be positive"));
            }
        }
        Ok(())
    }
}

impl From<f64> for Profile {
    fn from(v: f64) -> Self {
        Profile::Constant(v)
    }
}
