//! The step-size controller of adaptive time stepping (docs/numerics.md §11): a PI
//! controller (Gustafsson 1991) on the local error estimate of the generalized-α step,
//! with rejection, between `numerics.dt_min` and `numerics.dt_max`.
//!
//! The estimate of [`super::RodSolver::local_error`] behaves like C h³ y‴ (second-order
//! scheme, order-3 local error), so with ε = error/tol the elementary controller is
//! h₊ = h ε^(−1/3); the PI form h₊ = h ε_n^(−k_I) (ε_{n−1}/ε_n)^(k_P), k_I = 0.2,
//! k_P = 0.1, smooths the sequence of steps (fewer rejections at the edges of a snap).
//! Changes by less than [`KEEP_BAND`] are not made, so that runs of equal steps keep their
//! LU factors.

use super::numerics::Numerics;

/// Safety factor on every proposed change (–).
const SAFETY: f64 = 0.9;
/// Largest growth of the step from one accepted step to the next (–).
const MAX_GROWTH: f64 = 4.0;
/// Largest reduction of the step at one rejection or accepted step (–).
const MAX_SHRINK: f64 = 0.2;
/// Reduction of the step after a failed Newton iteration (no error estimate) (–).
const NEWTON_SHRINK: f64 = 0.25;
/// Integral gain k_I of the PI controller (–): 0.6/k for the order-k = 3 estimate, twice
/// Gustafsson's 0.3/k, so that the steady step sits within the keep band of the optimum
/// (at 0.3/k, steps growing by less than [`KEEP_BAND`] stall at ~40 % of it).
const K_I: f64 = 0.2;
/// Proportional gain k_P of the PI controller (–), 0.3/k (k = 3).
const K_P: f64 = 0.1;
/// Proposed growth below which the step is kept as it is (–): equal steps keep the LU
/// factors of the chord iterations.
pub const KEEP_BAND: f64 = 1.2;

/// What the controller says about a step attempt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Verdict {
    /// The step is accepted; the next one should be this long (s).
    Accept {
        /// Proposed length of the next step (s).
        next_h: f64,
    },
    /// The step is rejected; try again with this length (s).
    Retry {
        /// Length of the retry (s).
        h: f64,
    },
    /// The step is rejected and no step of at least `dt_min` is left to try.
    GiveUp,
}

/// Step-size controller state: the proposed step and the last accepted error.
#[derive(Clone, Debug, PartialEq)]
pub struct StepController {
    tol: f64,
    dt_min_s: f64,
    dt_max_s: f64,
    /// Proposed length of the next step (s).
    proposal_s: f64,
    /// ε of the last accepted step (error/tol), for the proportional term.
    last_ratio: Option<f64>,
    /// The last attempt was rejected: the next accepted step may not grow.
    after_rejection: bool,
}

impl StepController {
    /// A controller with the tolerance and step bounds of `numerics`, starting from a
    /// proposal of `first_h_s` (s), clamped into [dt_min, dt_max].
    pub fn new(numerics: &Numerics, first_h_s: f64) -> Self {
        StepController {
            tol: numerics.error_tol,
            dt_min_s: numerics.dt_min_s,
            dt_max_s: numerics.dt_max_s,
            proposal_s: first_h_s.clamp(numerics.dt_min_s, numerics.dt_max_s),
            last_ratio: None,
            after_rejection: false,
        }
    }

    /// Starts over (no error history) with a proposal of `h` (s), clamped into
    /// [dt_min, dt_max]: for adaptive substeps that take over a failed fixed step.
    pub fn restart_from(&mut self, h: f64) {
        self.proposal_s = h.clamp(self.dt_min_s, self.dt_max_s);
        self.last_ratio = None;
        self.after_rejection = true;
    }

    /// The length the next step should have (s).
    pub fn proposal(&self) -> f64 {
        self.proposal_s
    }

    /// Judges a converged step of length `h` (s) whose local error estimate is `error`
    /// (scaled, as [`super::RodSolver::local_error`]); a NaN error is a rejection.
    pub fn judge(&mut self, h: f64, error: f64) -> Verdict {
        let ratio = error / self.tol;
        // A NaN error is a rejection too.
        if ratio.is_nan() || ratio > 1.0 {
            let shrink = if ratio.is_finite() {
                (SAFETY * ratio.powf(-1.0 / 3.0)).clamp(MAX_SHRINK, SAFETY)
            } else {
                MAX_SHRINK
            };
            return self.retry(h, h * shrink);
        }
        let ratio = ratio.max(1e-10);
        let mut factor = SAFETY * ratio.powf(-K_I);
        if let Some(last) = self.last_ratio {
            factor *= (last / ratio).powf(K_P);
        }
        factor = factor.clamp(MAX_SHRINK, MAX_GROWTH);
        if self.after_rejection {
            factor = factor.min(1.0);
        }
        if (1.0..KEEP_BAND).contains(&factor) {
            factor = 1.0;
        }
        self.last_ratio = Some(ratio);
        self.after_rejection = false;
        // A step cut short to land on an output time does not shrink the proposal.
        let cut = h < self.proposal_s;
        let mut next = h * factor;
        if cut && factor >= 1.0 {
            next = next.max(self.proposal_s);
        }
        self.proposal_s = next.clamp(self.dt_min_s, self.dt_max_s);
        Verdict::Accept {
            next_h: self.proposal_s,
        }
    }

    /// A step of length `h` (s) failed without an error estimate (Newton did not converge,
    /// the closure check or the projection failed): retry shorter.
    pub fn failed(&mut self, h: f64) -> Verdict {
        self.retry(h, h * NEWTON_SHRINK)
    }

    /// The attempt of length `tried` (s) is rejected; the next try is `h` (s), but not below
    /// dt_min: the last try is dt_min itself, after which the controller gives up.
    fn retry(&mut self, tried: f64, h: f64) -> Verdict {
        self.after_rejection = true;
        if tried <= self.dt_min_s * (1.0 + 1e-9) {
            return Verdict::GiveUp;
        }
        if h < self.dt_min_s {
            self.proposal_s = self.dt_min_s;
            return Verdict::Retry { h: self.dt_min_s };
        }
        self.proposal_s = h.min(self.dt_max_s);
        Verdict::Retry { h: self.proposal_s }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn controller() -> StepController {
        let numerics = Numerics {
            error_tol: 1e-4,
            dt_min_s: 1e-6,
            dt_max_s: 1.0,
            ..Numerics::default()
        };
        StepController::new(&numerics, 0.01)
    }

    #[test]
    fn small_errors_grow_the_step_and_large_ones_reject_it() {
        let mut c = controller();
        match c.judge(0.01, 1e-7) {
            Verdict::Accept { next_h } => assert!(next_h > 0.01, "{next_h}"),
            other => panic!("{other:?}"),
        }
        match c.judge(c.proposal(), 1e-2) {
            Verdict::Retry { h } => assert!(h < 0.01, "{h}"),
            other => panic!("{other:?}"),
        }
        // No growth on the first accepted step after a rejection.
        let before = c.proposal();
        match c.judge(before, 1e-9) {
            Verdict::Accept { next_h } => assert!(next_h <= before, "{next_h} {before}"),
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn steady_error_at_the_tolerance_keeps_the_step() {
        let mut c = controller();
        for _ in 0..5 {
            let h = c.proposal();
            // An error of 0.8 tol: growth 0.9 · 0.8^(−0.2) ≈ 0.94 → shrinks slowly, never rejects.
            assert!(matches!(c.judge(h, 0.8e-4), Verdict::Accept { .. }));
        }
        assert!(
            c.proposal() < 0.01 && c.proposal() > 0.005,
            "{}",
            c.proposal()
        );
    }

    #[test]
    fn controller_converges_to_the_step_of_the_tolerance() {
        // error = C h³ with C chosen so that h* = 0.05 gives error = tol.
        let tol = 1e-4;
        let c3 = tol / 0.05f64.powi(3);
        let mut c = controller();
        let mut h = c.proposal();
        for _ in 0..60 {
            match c.judge(h, c3 * h.powi(3)) {
                Verdict::Accept { next_h } => h = next_h,
                Verdict::Retry { h: r } => h = r,
                Verdict::GiveUp => panic!("gave up"),
            }
        }
        // Within the keep band below the optimum (safety 0.9, no growth by less than 1.2).
        assert!(h > 0.03 && h <= 0.05, "{h}");
    }

    #[test]
    fn failures_below_dt_min_give_up() {
        let mut c = controller();
        let mut h = 0.01;
        let mut tries = 0;
        loop {
            tries += 1;
            match c.failed(h) {
                Verdict::Retry { h: r } => {
                    assert!(r >= 1e-6);
                    h = r;
                }
                Verdict::GiveUp => break,
                other => panic!("{other:?}"),
            }
            assert!(tries < 20);
        }
        assert_eq!(h, 1e-6, "the last try is dt_min itself");
    }
}
