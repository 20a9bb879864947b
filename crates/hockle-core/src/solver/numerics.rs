//! Parameters of the discretization and the nonlinear solve (docs/numerics.md §2, §5, §11).

/// Time step, dissipation and Newton settings. Defaults: the paper's Table 1 step
/// (Δt = 0.1 s) with error-controlled substeps where it fails ([`DtMode::Hybrid`]) and
/// WHOI Cable's default dissipation (ρ∞ = 0.5); [`DtMode::Fixed`] is the paper's protocol
/// with fixed steps only.
#[derive(Clone, Debug, PartialEq)]
pub struct Numerics {
    /// Time step Δt (s): the step itself in [`DtMode::Fixed`]; the output interval (the time
    /// grid that `Simulation::step` advances by and outputs are written on) in
    /// [`DtMode::Adaptive`].
    pub dt_s: f64,
    /// How the step length is chosen.
    pub dt_mode: DtMode,
    /// Smallest step the adaptive controller may take before it reports a failure (s).
    pub dt_min_s: f64,
    /// Largest step the adaptive controller may take (s).
    pub dt_max_s: f64,
    /// Tolerance of the adaptive controller on the local error estimate, in the scaled
    /// units of the unknowns (docs/numerics.md §11) (–).
    pub error_tol: f64,
    /// Most substeps within one Δt once error-controlled substeps take part in it (every
    /// substep of an adaptive step, those of a hybrid step from its first error-controlled
    /// window on) before the step is reported as failed (–).
    pub max_substeps: u64,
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
    /// How the Newton matrix is factored and solved.
    pub linear_solver: LinearSolver,
    /// Order of the space discretization (docs/numerics.md §3, §3.1).
    pub space_order: SpaceOrder,
}

/// Order of accuracy in Δs of the rows on each interval (docs/numerics.md §3.1).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum SpaceOrder {
    /// The centred box scheme (the paper's): second order.
    #[default]
    Second,
    /// Hermite–Simpson (three-point Lobatto IIIA) collocation with the midpoints condensed
    /// ([`super::hermite_simpson`]): fourth order.
    Fourth,
}

impl SpaceOrder {
    /// The order as written in scene files and on the command line (2 or 4).
    pub fn order(self) -> u32 {
        match self {
            SpaceOrder::Second => 2,
            SpaceOrder::Fourth => 4,
        }
    }

    /// The order `n` (2 or 4), or a reason why not.
    pub fn from_order(n: i64) -> Result<Self, String> {
        match n {
            2 => Ok(SpaceOrder::Second),
            4 => Ok(SpaceOrder::Fourth),
            other => Err(format!("{other} is not one of 2, 4")),
        }
    }
}

impl std::str::FromStr for SpaceOrder {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        s.trim()
            .parse::<i64>()
            .map_err(|_| format!("'{s}' is not one of 2, 4"))
            .and_then(SpaceOrder::from_order)
    }
}

/// How the time step is chosen (docs/numerics.md §11).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum DtMode {
    /// Steps chosen by a local error estimate and a PI controller between `dt_min` and
    /// `dt_max`, cut to land on the output times (multiples of `dt`); the far end is
    /// projected onto its clamp after each step.
    Adaptive,
    /// Steps of `dt`, halved up to `max_halvings` times when Newton fails (the paper's
    /// protocol with its Table-1 Δt); a step that still fails is reported.
    Fixed,
    /// [`DtMode::Fixed`], but a step that fails after its halvings is taken over by
    /// [`DtMode::Adaptive`] substeps for a window of the shortest halved length, after which
    /// substeps of that length are tried again (and a failing one opens the next window),
    /// instead of being reported: the paper's steps wherever they work, error control where
    /// they do not (a fast start, a snap).
    #[default]
    Hybrid,
}

impl DtMode {
    /// The name used in scene files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            DtMode::Adaptive => "adaptive",
            DtMode::Fixed => "fixed",
            DtMode::Hybrid => "hybrid",
        }
    }
}

impl std::str::FromStr for DtMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "adaptive" => Ok(DtMode::Adaptive),
            "fixed" => Ok(DtMode::Fixed),
            "hybrid" => Ok(DtMode::Hybrid),
            other => Err(format!("'{other}' is not one of hybrid, adaptive, fixed")),
        }
    }
}

/// The linear solver of the Newton iteration. Both are Gaussian elimination with partial
/// pivoting and give the same iterates to round-off; they differ in speed only.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum LinearSolver {
    /// Interval by interval in the matrix's block structure, with each interval's
    /// elimination stored as small explicit matrices ([`super::abd`]): the fast default.
    #[default]
    Block,
    /// A general banded LU ([`super::banded`], LAPACK's `dgbtf2`): the reference for speed
    /// comparisons.
    Banded,
}

impl LinearSolver {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            LinearSolver::Block => "block",
            LinearSolver::Banded => "banded",
        }
    }
}

impl std::str::FromStr for LinearSolver {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "block" => Ok(LinearSolver::Block),
            "banded" => Ok(LinearSolver::Banded),
            other => Err(format!("'{other}' is not one of block, banded")),
        }
    }
}

impl Default for Numerics {
    fn default() -> Self {
        Numerics {
            dt_s: 0.1,
            dt_mode: DtMode::Hybrid,
            dt_min_s: 1e-9,
            dt_max_s: 1.0,
            error_tol: 1e-3,
            max_substeps: 5_000,
            rho_inf: 0.5,
            newton_tol: 1e-10,
            max_newton_iters: 25,
            max_halvings: 6,
            closure_gain: 0.2,
            max_closure: 1e-2,
            imperfection_m: 1e-3,
            reuse_factors: true,
            quadratic_predictor: true,
            linear_solver: LinearSolver::Block,
            space_order: SpaceOrder::Second,
        }
    }
}

impl Numerics {
    /// True for [`DtMode::Adaptive`] (every step error-controlled).
    pub fn is_adaptive(&self) -> bool {
        self.dt_mode == DtMode::Adaptive
    }
}
