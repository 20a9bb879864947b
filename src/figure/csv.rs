//! The CSV files behind the figures: the long "series" table shared by the P(d) and energy
//! figures, and writing any table with an error that names the file.

use super::dynamic::Sample;
use crate::equilibrium::{BranchPoint, BranchSet, SpecialKind};
use anyhow::Context;
use std::fmt::Write as _;
use std::path::Path;

/// Header of the series table: one row per sample of a dynamic run (`t` and `K` set,
/// `stable` empty), per equilibrium point (`t` and `K` empty, `stable` 1 or 0) or per
/// marker (`series` names it: `triangle`, `asterisk`).
pub const SERIES_HEADER: &str = "series,t,d,P,U,U_b,U_t,phi,K,stable";

/// A series table being filled.
#[derive(Clone, Debug)]
pub struct SeriesCsv {
    text: String,
}

impl Default for SeriesCsv {
    fn default() -> Self {
        SeriesCsv {
            text: format!("{SERIES_HEADER}\n"),
        }
    }
}

impl SeriesCsv {
    /// One row per sample, under the name `series`.
    pub fn dynamic(&mut self, series: &str, samples: &[Sample]) {
        for s in samples {
            self.sample(series, s);
        }
    }

    /// One row for the sample `s` (a dynamic run's point, or a marker on it).
    pub fn sample(&mut self, series: &str, s: &Sample) {
        let _ = writeln!(
            self.text,
            "{series},{:.4},{:.6},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},",
            s.t, s.d, s.p, s.u, s.u_b, s.u_t, s.phi, s.k
        );
    }

    fn point(&mut self, series: &str, p: &BranchPoint) {
        let _ = writeln!(
            self.text,
            "{series},,{:.6},{:.6e},{:.6e},{:.6e},{:.6e},{:.6e},,{}",
            p.d,
            p.p,
            p.u,
            p.u_b,
            p.u_t,
            p.phi,
            u8::from(p.stable())
        );
    }

    /// Every point of every branch (series `{prefix}branch {label}`) and every bifurcation
    /// (series `{prefix}triangle`).
    pub fn branches(&mut self, prefix: &str, set: &BranchSet) {
        for b in &set.branches {
            let name = format!("{prefix}branch {}", b.label);
            for p in &b.points {
                self.point(&name, p);
            }
        }
        for sp in set
            .special
            .iter()
            .filter(|s| s.kind == SpecialKind::Bifurcation)
        {
            self.point(&format!("{prefix}triangle"), &sp.point);
        }
    }

    /// Writes the table to `path`.
    ///
    /// # Errors
    /// The file cannot be written (the error names it).
    pub fn write(&self, path: &Path) -> anyhow::Result<()> {
        write_text(path, &self.text)
    }
}

/// Writes `text` to `path`.
///
/// # Errors
/// The file cannot be written (the error names it).
pub fn write_text(path: &Path, text: &str) -> anyhow::Result<()> {
    std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))
}
