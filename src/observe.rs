//! Observables of the rod, normalized exactly as the paper: end tension P (eq. 13), end
//! torque T (eq. 15), strain energy U (eq. 16) split into bending and torsion, loop angle φ
//! (eq. 22), twist, writhe and link, and the closure error of the reconstruction.

/// CSV header of the observables, in the order of DESIGN.md §5.
pub const CSV_HEADER: &str = "t,d,P,T,U,U_b,U_t,phi,Tw,Wr,closure,newton_iters";

/// One row of observables at one time level.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Observables {
    /// Time t (s).
    pub t: f64,
    /// End shortening d, normalized by L (–).
    pub d: f64,
    /// End tension P = f3(0) L² / (4π² A) (–), tension positive.
    pub end_tension: f64,
    /// End torque T = q3(0) L / (2π A) (–).
    pub end_torque: f64,
    /// Strain energy U = L/(4π²A) ∫ S_e ds (–).
    pub strain_energy: f64,
    /// Bending part U_b of U (–).
    pub bending_energy: f64,
    /// Torsional part U_t of U (–).
    pub torsion_energy: f64,
    /// Loop angle φ = arccos(a3(0)·a3(s_tip)) (rad).
    pub loop_angle: f64,
    /// Twist Tw = (1/2π) ∫ κ3 ds (turns).
    pub twist: f64,
    /// Writhe Wr of the rod closed by the clamp axis (turns).
    pub writhe: f64,
    /// Closure error: |position mismatch|/L + rotation mismatch (rad) at the moving clamp.
    pub closure_error: f64,
    /// Newton iterations used by the last step (all substeps together).
    pub newton_iters: u32,
}

impl Observables {
    /// Link Lk = Tw + Wr (turns).
    pub fn link(&self) -> f64 {
        self.twist + self.writhe
    }

    /// The row as CSV, matching [`CSV_HEADER`].
    pub fn csv_row(&self) -> String {
        format!(
            "{:.6},{:.8},{:.8e},{:.8e},{:.8e},{:.8e},{:.8e},{:.8e},{:.8e},{:.8e},{:.3e},{}",
            self.t,
            self.d,
            self.end_tension,
            self.end_torque,
            self.strain_energy,
            self.bending_energy,
            self.torsion_energy,
            self.loop_angle,
            self.twist,
            self.writhe,
            self.closure_error,
            self.newton_iters
        )
    }
}
