//! Parameters of the discretization and the nonlinear solve (DESIGN.md §3).

/// Time step, dissipation and Newton settings. Defaults: the paper's Table 1 step
/// (Δt = 0.1 s) and WHOI Cable's default dissipation (ρ∞ = 0.5).
#[derive(Clone, Debug, PartialEq)]
pub struct Numerics {
    /// Time step Δt (s).
    pub dt_s: f64,
    /// Spectral radius at infinity of the generalized-α scheme, ρ∞ ∈ [0, 1]
    /// (1: no numerical dissipation).
    pub rho_inf: f64,
    /// Newton convergence tolerance on the scaled update (–).
    pub newton_tol: f64,
    /// Newton iterations allowed per (sub)step.
    pub max_newton_iters: u32,
    /// How many times a failing step may be halved before it is rejected.
    pub max_halvings: u32,
    /// Fraction of the closure error removed per step by the end-clamp correction (–).
    pub closure_gain: f64,
    /// Largest closure error a (sub)step may leave when it made the error grow (–): a
    /// converged step beyond it is too coarse for the motion and is halved.
    pub max_closure: f64,
    /// Amplitude of the initial in-plane imperfection of the straight rod (m).
    pub imperfection_m: f64,
    /// Keep the LU factors between Newton iterations and steps (chord iterations); `false`
    /// forms a fresh Jacobian at every iteration (the reference for speed comparisons).
    pub reuse_factors: bool,
    /// Start each step's Newton iteration from a quadratic extrapolation of the last levels
    /// (`false`: the linear predictor y⁰ + Δt ẏ⁰, the reference for speed comparisons).
    pub quadratic_predictor: bool,
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            dt_s: 0.1,
            rho_inf: 0.5,
            newton_tol: 1e-10,
            max_newton_iters: 25,
            max_halvings: 6,
            closure_gain: 0.2,
            max_closure: 1e-2,
            imperfection_m: 1e-3,
            reuse_factors: true,
            quadratic_predictor: true,
        }
    }
}
