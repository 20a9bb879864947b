//! One time step of the rod: the chord and damped Newton iterations over the whole grid,
//! the LU solve (block or banded), and the generalized-α update of the history
//! (docs/numerics.md §5, §11).

use super::abd::AbdMatrix;
use super::banded::{BandedError, BandedMatrix};
use super::contact_step::ContactStep;
use super::discretization::{BANDWIDTH, JacobianSink, NODE_DOF, Scales, StepLoads, StepProblem};
use super::ends::{EndCondition, Ends};
use super::floor_step::FloorStep;
use super::generalized_alpha::GeneralizedAlpha;
use super::hermite_simpson::{Midpoints, midpoint_stencil};
use super::numerics::{LinearSolver, Numerics, SpaceOrder};
use crate::contact::ContactModel;
use crate::contact::clamp_body::ClampBodies;
use crate::contact::floor::FloorModel;
use crate::geometry::{Centerline, exp_so3};
use crate::rod::{
    Constitutive, DragModel, Fluid, InertiaModel, NodeState, RodParams, RodState, StokesDrag,
};
use nalgebra::Vector3;
use std::cell::RefCell;

/// Why one attempt at a (sub)step failed.
#[derive(Clone, Copy, Debug, thiserror::Error, PartialEq)]
pub enum FailureCause {
    /// The Newton matrix had a zero pivot.
    #[error(transparent)]
    Singular(#[from] BandedError),
    /// Newton did not reach the tolerance in the allowed iterations.
    #[error("Newton did not converge in {iterations} iterations (scaled residual {residual:.3e})")]
    NotConverged {
        /// Iterations done.
        iterations: u32,
        /// Scaled residual norm reached.
        residual: f64,
    },
    /// The line search found no decrease of the residual.
    #[error("the Newton line search stalled (scaled residual {residual:.3e})")]
    Stalled {
        /// Scaled residual norm reached.
        residual: f64,
    },
    /// A number became NaN or infinite.
    #[error("the solution became non-finite")]
    NonFinite,
    /// The step converged but left the rod's far end off its clamp by more than allowed
    /// (the step is too long for the motion).
    #[error("the step left a closure error of {closure:.3e} (limit {limit:.1e})")]
    ClosureGrowth {
        /// Closure error after the step (–).
        closure: f64,
        /// The allowed closure error, `numerics.max_closure` (–).
        limit: f64,
    },
    /// The step converged but its local error estimate stayed above the tolerance at the
    /// smallest step allowed (adaptive steps, docs/numerics.md §11).
    #[error("the local error estimate {error:.3e} stays above the tolerance {tol:.1e}")]
    ErrorTooLarge {
        /// The scaled local error estimate of the last attempt (–).
        error: f64,
        /// `numerics.error_tol` (–).
        tol: f64,
    },
    /// The substeps of one Δt under error control used up `numerics.max_substeps` (a motion
    /// faster than the scene can follow in bounded work; the last good state is kept).
    #[error("{substeps} substeps did not reach the end of the step (numerics.max_substeps)")]
    SubstepBudget {
        /// Substeps taken (–).
        substeps: u64,
    },
    /// The far end could not be projected onto its clamp pose (adaptive steps).
    #[error("the closure projection did not converge (closure error {closure:.3e})")]
    ProjectionFailed {
        /// Closure error left after the projection's iterations (–).
        closure: f64,
    },
    /// The reconstructed rod passes through itself after the step (self-contact on).
    #[error("the step would make the rod pass through itself (surface gap {gap_m:.3e} m)")]
    Interpenetration {
        /// The most negative surface gap between two pieces of the tube (m).
        gap_m: f64,
    },
    /// The step's motion carries the tube through itself between two shapes that keep
    /// their gaps (self-contact on; [`crate::contact::sweep`]).
    #[error(
        "the step would carry the rod through itself (segments {a} and {b} meet at {:.0} % of it)",
        100.0 * fraction
    )]
    PassThrough {
        /// The first segment of the pair (nodes a, a + 1).
        a: usize,
        /// The second segment of the pair.
        b: usize,
        /// Where in the step they meet, as a fraction of its motion.
        fraction: f64,
    },
    /// The step's motion carries a node through a clamp's body
    /// ([`crate::contact::clamp_body`]).
    #[error("the step would carry node {node} through the body of a clamp")]
    ThroughClampBody {
        /// The node whose straight path crosses the body.
        node: usize,
    },
}

/// Prescribed motion of the moving clamp over one step, body components of its frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ClampMotion {
    /// Velocity of the clamp (m/s) at the new level.
    pub velocity: Vector3<f64>,
    /// Angular velocity of the clamp (rad/s) at the new level.
    pub angular_velocity: Vector3<f64>,
    /// Leave the clamp free to slide along its a3 (zero axial force f3 instead of the
    /// axial velocity): the clamped–sliding end of a linear beam test.
    pub axial_free: bool,
}

/// The rod's discrete state with its generalized-α history, and all work storage of the
/// step: after construction, stepping allocates nothing.
pub struct RodSolver {
    constitutive: Constitutive,
    /// The material samples at the interval midpoints for the fourth-order rows; `None`:
    /// the box scheme.
    constitutive_mid: Option<Constitutive>,
    /// The new level's midpoint unknowns of the step being committed (fourth order).
    mid_new: Vec<[f64; NODE_DOF]>,
    ds: f64,
    diameter_m: f64,
    fluid: Option<Fluid>,
    numerics: Numerics,
    alpha: GeneralizedAlpha,
    scales: Scales,
    /// The scales without thermal forces (rod length, stiffness and inertial or viscous time).
    base_scales: Scales,
    /// The scales of the viscous time with Stokes drag: the base of an overdamped rod, of
    /// one whose inertia its steps cannot resolve, and of every thermal step (their
    /// dynamics are the overdamped ones; docs/numerics.md §14.3.1).
    viscous_scales: Option<Scales>,
    /// Whether the scene's Δt is at least [`UNRESOLVED_INERTIA`] times the velocities'
    /// inertial time m/ξ_n (Stokes drag, with inertia): then the velocities are damped in
    /// the step with or without thermal forces (docs/numerics.md §14.3.1).
    unresolved_by_step: bool,
    /// The current time level with its history.
    level: Level,
    /// A saved level to return to when a converged step is rejected by the caller.
    backup: Level,
    /// A second saved level: the start of a whole step of the caller's.
    step_start: Level,
    /// Local error estimate of the last step (when estimated; NaN before the first).
    local_error: f64,
    /// Whether steps estimate their local error (adaptive steps).
    estimate_error: bool,
    /// Gravity, added mass and Stokes drag of the steps.
    loads: StepLoads,
    /// Net weight per length (m − ρ_f πD²/4) g at each node, inertial (N/m); empty: none.
    weight: Vec<Vector3<f64>>,
    /// The end conditions.
    ends: Ends,
    /// Displacement (body, m) and rotation vector (rad) of node 0 over the last
    /// [`RodSolver::relax_to_equilibrium`] step: h v¹_0 and h ω¹_0.
    relaxed_end_motion: (Vector3<f64>, Vector3<f64>),
    // Work storage.
    y0: Vec<[f64; 9]>,
    flow_body: Vec<Vector3<f64>>,
    /// The far-field flow in body components at each node (m/s), for the fourth-order rows.
    flow_body_nodes: Vec<Vector3<f64>>,
    /// The flow and the net weight in body components at the interval midpoints (m/s,
    /// N/m), interpolated from the nodes' once per step (fourth-order rows; the weight
    /// empty without gravity).
    flow_body_mid: Vec<Vector3<f64>>,
    weight_body_mid: Vec<Vector3<f64>>,
    /// Self-contact of the steps (docs/numerics.md §13); `None`: off.
    contact: Option<RefCell<ContactStep>>,
    /// Floor contact of the steps (docs/numerics.md §13.2); `None`: no floor.
    floor: Option<RefCell<FloorStep>>,
    /// The clamps' bodies as obstacles to the tube (docs/numerics.md §13.4); `None`: none.
    clamp_bodies: Option<RefCell<FloorStep>>,
    /// Standard deviations of the thermal force and moment per length on an interval over a
    /// step of 1 s, body components, √(2 k_B T ξ/Δs) (N s^½/m, N s^½; docs/numerics.md
    /// §14.2); `None`: no thermal forces.
    thermal_strength: Option<(Vector3<f64>, Vector3<f64>)>,
    work: NewtonWork,
}

/// One time level of the solver: the state with its generalized-α history (the rates and
/// their change, the α-level force and its divided differences, the time). Step rejection
/// and rollback copy whole levels with [`Level::copy_from`], which allocates nothing.
#[derive(Clone, Debug)]
pub(crate) struct Level {
    /// State at this time level (f extrapolated to this level).
    state: RodState,
    /// Rates of (v, ω, κ) at this level.
    rates: Vec<[f64; 9]>,
    /// Change of those rates over the last step divided by its length, for the predictor.
    accel: Vec<[f64; 9]>,
    /// Force at the last step's α level (N).
    f_alpha: Vec<Vector3<f64>>,
    /// Rate of change of the α-level force over the last step (N/s), for the predictor.
    f_alpha_rate: Vec<Vector3<f64>>,
    /// Second divided difference of the α-level force over the last two steps (N/s²).
    f_alpha_accel: Vec<Vector3<f64>>,
    /// The α-level time of the last step (s).
    f_alpha_time: Option<f64>,
    /// The α-level time of the step before (for the divided differences) (s).
    f_alpha_time_prev: Option<f64>,
    /// Length of the step that ended at this level (s); `None` at the start.
    h_last: Option<f64>,
    /// Time of this level (s).
    time_s: f64,
    /// Values of `v, ω, κ` at the interval midpoints (fourth-order rows only; empty
    /// otherwise).
    mid: Vec<[f64; 9]>,
    /// Their rates.
    mid_rates: Vec<[f64; 9]>,
}

impl Level {
    /// Forgets the rates and the force's history (a level at rest in its state): what the
    /// thermal kicks left there says nothing about the motion that follows them.
    fn forget_rates(&mut self) {
        for rates in [&mut self.rates, &mut self.accel, &mut self.mid_rates] {
            rates.fill([0.0; 9]);
        }
        for history in [&mut self.f_alpha_rate, &mut self.f_alpha_accel] {
            history.fill(Vector3::zeros());
        }
        self.f_alpha_time = None;
        self.f_alpha_time_prev = None;
    }

    /// The level of `state` at rest (zero rates, no force history) at time 0; with
    /// `midpoints`, the curvature at the interval midpoints is interpolated from the nodes'
    /// to fourth order ([`midpoint_curvature`]).
    fn at_rest(state: RodState, midpoints: bool) -> Self {
        let nodes = state.nodes.len();
        let intervals = if midpoints { nodes - 1 } else { 0 };
        let mid = (0..intervals)
            .map(|e| {
                let k = midpoint_curvature(&state.nodes, e);
                [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, k.x, k.y, k.z]
            })
            .collect();
        Level {
            mid,
            mid_rates: vec![[0.0; 9]; intervals],
            f_alpha: state.nodes.iter().map(|n| n.f).collect(),
            state,
            rates: vec![[0.0; 9]; nodes],
            accel: vec![[0.0; 9]; nodes],
            f_alpha_rate: vec![Vector3::zeros(); nodes],
            f_alpha_accel: vec![Vector3::zeros(); nodes],
            f_alpha_time: None,
            f_alpha_time_prev: None,
            h_last: None,
            time_s: 0.0,
        }
    }

    /// Makes this level a copy of `other` (of the same grid) without allocating.
    pub(crate) fn copy_from(&mut self, other: &Level) {
        self.state.nodes.copy_from_slice(&other.state.nodes);
        self.rates.copy_from_slice(&other.rates);
        self.accel.copy_from_slice(&other.accel);
        self.f_alpha.copy_from_slice(&other.f_alpha);
        self.f_alpha_rate.copy_from_slice(&other.f_alpha_rate);
        self.f_alpha_accel.copy_from_slice(&other.f_alpha_accel);
        self.f_alpha_time = other.f_alpha_time;
        self.f_alpha_time_prev = other.f_alpha_time_prev;
        self.h_last = other.h_last;
        self.time_s = other.time_s;
        self.mid.copy_from_slice(&other.mid);
        self.mid_rates.copy_from_slice(&other.mid_rates);
    }
}

/// The curvature at the midpoint of interval `e` by [`midpoint_stencil`] (1/m).
fn midpoint_curvature(nodes: &[NodeState], e: usize) -> Vector3<f64> {
    midpoint_stencil(nodes.len() - 1, e)
        .iter()
        .map(|&(j, w)| nodes[j].k * w)
        .sum()
}

/// The Newton matrix in the storage of the chosen [`LinearSolver`].
enum NewtonMatrix {
    Block(Box<AbdMatrix>),
    Banded(BandedMatrix),
}

impl NewtonMatrix {
    fn new(solver: LinearSolver, intervals: usize) -> Self {
        match solver {
            LinearSolver::Block => NewtonMatrix::Block(Box::new(AbdMatrix::new(intervals))),
            LinearSolver::Banded => NewtonMatrix::Banded(BandedMatrix::new(
                NODE_DOF * (intervals + 1),
                BANDWIDTH,
                BANDWIDTH,
            )),
        }
    }

    /// Residual and Jacobian of `problem` at `x` into `res` and this matrix.
    fn assemble(&mut self, problem: &StepProblem<'_>, x: &[f64], res: &mut [f64]) {
        match self {
            NewtonMatrix::Block(m) => problem.residual_and_jacobian(x, res, m.as_mut()),
            NewtonMatrix::Banded(m) => problem.residual_and_jacobian(x, res, m),
        }
    }

    fn factor(&mut self) -> Result<(), BandedError> {
        match self {
            NewtonMatrix::Block(m) => m.factor(),
            NewtonMatrix::Banded(m) => m.factor(),
        }
    }

    fn solve(&self, b: &mut [f64]) {
        match self {
            NewtonMatrix::Block(m) => m.solve(b),
            NewtonMatrix::Banded(m) => m.solve(b),
        }
    }
}

/// Work vectors of the Newton iteration.
#[derive(Default)]
struct NewtonWork {
    x: Vec<f64>,
    x_trial: Vec<f64>,
    dx: Vec<f64>,
    res: Vec<f64>,
    res_trial: Vec<f64>,
    jac: Option<NewtonMatrix>,
    /// The step length `jac` holds valid LU factors for (from an earlier iteration or step).
    factored_for: Option<f64>,
    /// Relative difference of step lengths within which kept factors are tried (0: the
    /// same length only).
    factor_slack: f64,
    /// Work counters.
    stats: SolverStats,
}

/// Work counters of the Newton iteration since the solver was built.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SolverStats {
    /// Jacobians formed and factored.
    pub factorizations: u64,
    /// Newton and chord iterations (each one linear solve).
    pub iterations: u64,
    /// Steps whose chord iterations with kept factors did not converge fast enough.
    pub chord_fallbacks: u64,
}

impl NewtonWork {
    /// Whether the kept factors may serve chord iterations of a step of length `h`: those of
    /// the same length, or (adaptive steps) of a length within `factor_slack` of it — the
    /// chord's contraction test decides whether they are good enough.
    fn factors_fit(&self, h: f64) -> bool {
        match self.factored_for {
            Some(hf) if self.factor_slack == 0.0 => hf == h,
            Some(hf) => (h / hf - 1.0).abs() <= self.factor_slack,
            None => false,
        }
    }
}

/// Relative change of the step length within which adaptive steps keep their LU factors:
/// the Newton matrix's inertial part scales with 1/h, so factors of a step 20 % longer or
/// shorter contract the chord iteration by about 0.2 per iteration.
const ADAPTIVE_FACTOR_SLACK: f64 = 0.2;

/// Chord iterations tried with kept factors before a fresh Jacobian is formed.
const CHORD_ITERATIONS: u32 = 8;
/// Largest contraction ratio |δ_k|/|δ_{k−1}| accepted from chord iterations.
const CHORD_CONTRACTION: f64 = 0.3;
/// Largest first correction (scaled max-norm) from which chord iterations with a fresh
/// Jacobian are tried; farther off, undamped iterations may run to a wrong root, so damped
/// Newton goes on directly. Fig. 7's fresh chords start at a median 4e-10, 90 % below 1e-4.
const FRESH_CHORD_REACH: f64 = 1e-2;
/// Longest step, as a multiple of the last accepted one, over which the quadratic predictor
/// extrapolates the change of the rates that step measured (4: the largest growth the step
/// controller allows). Longer steps, such as a full Δt after a step's halved or
/// error-controlled substeps, start from the linear predictor: the change over a substep
/// 64 times shorter, extrapolated as h², sent Newton to a spurious root (stress case #5
/// of the CI seed, docs/numerics.md §5).
const QUADRATIC_REACH: f64 = 4.0;

/// Chord (simplified Newton) iterations with the factors kept in `w.jac` from an earlier
/// Jacobian of the same step length. Returns `Some(iterations)` when converged, `None` when
/// they contract too slowly or the first correction exceeds `reach` (scaled max-norm; then
/// `w.x` is left at the last, still improving, iterate). The first correction must also
/// contract against `previous`, the size of the update that led to `w.x` (∞ at a step's
/// start). With `residual_ready`, `w.res` already holds the residual at `w.x`.
fn chord(
    problem: &StepProblem<'_>,
    w: &mut NewtonWork,
    tol: f64,
    reach: f64,
    previous: f64,
    residual_ready: bool,
    iterations: &mut u32,
) -> Option<u32> {
    let jac = w.jac.as_ref()?;
    let mut previous = previous;
    for k in 0..CHORD_ITERATIONS {
        if k > 0 || !residual_ready {
            problem.residual(&w.x, &mut w.res);
        }
        for (d, r) in w.dx.iter_mut().zip(&w.res) {
            *d = -r;
        }
        jac.solve(&mut w.dx);
        if let Some(contact) = problem.contact {
            contact.borrow_mut().correct_solution_frozen(
                |b| jac.solve(b),
                &mut w.dx,
                problem.ds,
                &problem.scales,
                k == 0,
            );
        }
        let step_norm = inf_norm(&w.dx);
        if !step_norm.is_finite()
            || step_norm > CHORD_CONTRACTION * previous
            || (previous.is_infinite() && step_norm > reach)
        {
            return None;
        }
        // An undamped update that would carry the tube through itself is left to damped
        // Newton, whose line search cuts it (docs/numerics.md §13).
        if let Some(contact) = problem.contact
            && contact
                .borrow_mut()
                .update_crosses(&w.dx, problem.scales.unknown[0])
        {
            return None;
        }
        add_scaled(&mut w.x, &w.dx, &problem.scales);
        *iterations += 1;
        // Error estimate of a linearly converging iteration: θ/(1−θ)·|δ|.
        let theta = if previous.is_finite() {
            step_norm / previous
        } else {
            0.5
        };
        if step_norm < tol || theta / (1.0 - theta) * step_norm < tol {
            return Some(*iterations);
        }
        previous = step_norm;
    }
    None
}

/// Solves the step from the unknowns in `w.x`: first chord iterations with the factors kept
/// from earlier (if they belong to the same step length `h`); if those do not contract
/// fast enough, chord iterations with a Jacobian formed at the current iterate; if those
/// fail too, damped Newton with fresh Jacobians. Returns the iterations used.
fn newton(
    problem: &StepProblem<'_>,
    w: &mut NewtonWork,
    tol: f64,
    max_iters: u32,
    reuse: bool,
) -> Result<u32, FailureCause> {
    let mut iterations = 0u32;
    if reuse && w.factors_fit(problem.h) {
        w.x_trial.copy_from_slice(&w.x);
        if let Some(done) = chord(
            problem,
            w,
            tol,
            f64::INFINITY,
            f64::INFINITY,
            false,
            &mut iterations,
        ) {
            w.stats.iterations += u64::from(done);
            return Ok(done);
        }
        w.stats.chord_fallbacks += 1;
        // Go on from the chord iterate unless that went bad.
        if !w.x.iter().all(|x| x.is_finite()) {
            w.x.copy_from_slice(&w.x_trial);
        }
    }
    let mut start = NewtonStart::Fresh;
    if reuse && fresh_factors(problem, w) {
        // Chord iterations again, with one Jacobian at the current iterate: near the
        // solution these contract as fast as Newton for a fraction of the factorizations.
        w.x_trial.copy_from_slice(&w.x);
        let before = iterations;
        if let Some(done) = chord(
            problem,
            w,
            tol,
            FRESH_CHORD_REACH,
            f64::INFINITY,
            true,
            &mut iterations,
        ) {
            w.stats.iterations += u64::from(done);
            return Ok(done);
        }
        // Undamped, these may have gone far off: damped Newton starts from where they did,
        // with the factors formed there (and the residual, if they did not move).
        w.x.copy_from_slice(&w.x_trial);
        start = if iterations == before {
            NewtonStart::FactoredWithResidual
        } else {
            NewtonStart::Factored
        };
    }
    w.factored_for = None;
    let result = full_newton(problem, w, tol, max_iters, reuse, start, &mut iterations);
    w.stats.iterations += u64::from(iterations);
    // Factors of a failed solve's last iterate are no start for the next attempt.
    w.factored_for = result.is_ok().then_some(problem.h);
    result
}

/// Solves the Newton system in place with the factors of `jac`, corrected for the contact
/// pairs of the last residual by the Woodbury formula (docs/numerics.md §13).
fn solve_with_contact(jac: &NewtonMatrix, problem: &StepProblem<'_>, dx: &mut [f64]) {
    jac.solve(dx);
    if let Some(contact) = problem.contact {
        contact
            .borrow()
            .correct_solution(|b| jac.solve(b), dx, problem.ds, &problem.scales);
    }
}

/// Forms and factors the Jacobian at `w.x` for chord iterations; false if it is singular
/// or not finite (then damped Newton takes over and reports).
fn fresh_factors(problem: &StepProblem<'_>, w: &mut NewtonWork) -> bool {
    let Some(jac) = w.jac.as_mut() else {
        return false;
    };
    jac.assemble(problem, &w.x, &mut w.res);
    w.stats.factorizations += 1;
    let ok = jac.factor().is_ok();
    w.factored_for = ok.then_some(problem.h);
    ok
}

/// What the Newton work already holds for the iterate `w.x` when damped Newton starts.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum NewtonStart {
    /// Nothing: the residual and Jacobian are to be formed.
    Fresh,
    /// The factors of the Jacobian there; the residual is to be formed.
    Factored,
    /// The factors of the Jacobian and the residual (in `w.res`) there.
    FactoredWithResidual,
}

/// Damped Newton with a fresh Jacobian at every iteration, from `w.x`, with what `start`
/// says is already formed there. With `reuse`, self-contact off and no tension–torsion
/// coupling, once an update is taken undamped and is at most [`CHORD_CONTRACTION`] of the
/// one before (or is the first), chord iterations with its factors go on from there
/// (docs/numerics.md §5): each must contract by that ratio again, for a residual and a
/// solve each instead of an assembly and a factorization; if they stop contracting, Newton
/// resumes from their last iterate.
#[allow(clippy::too_many_arguments)]
fn full_newton(
    problem: &StepProblem<'_>,
    w: &mut NewtonWork,
    tol: f64,
    max_iters: u32,
    reuse: bool,
    start: NewtonStart,
    iterations: &mut u32,
) -> Result<u32, FailureCause> {
    let Some(jac) = w.jac.as_mut() else {
        return Err(FailureCause::NonFinite);
    };
    // Not with self-contact: in a pressed loop its substeps cost about the same either way
    // (5.8 against 6.3 ms), and the contact runs' chaotic pop-outs keep the iterates, and so
    // the realizations, they were measured on. Not with coupling: there a jump of the
    // tension costs no energy (§15), the step equations have roots the chord path can reach
    // (stress case #40), and no check tells them apart (docs/numerics.md §5).
    let chord_switch = reuse && problem.contact.is_none() && problem.constitutive.c5 == 0.0;
    let mut factored = start != NewtonStart::Fresh;
    match start {
        NewtonStart::Fresh => jac.assemble(problem, &w.x, &mut w.res),
        NewtonStart::Factored => problem.residual(&w.x, &mut w.res),
        NewtonStart::FactoredWithResidual => {}
    }
    let first = *iterations;
    let mut rnorm = two_norm(&w.res);
    if !rnorm.is_finite() {
        return Err(FailureCause::NonFinite);
    }
    let mut previous_step = f64::INFINITY;
    loop {
        if *iterations - first >= max_iters {
            return Err(FailureCause::NotConverged {
                iterations: *iterations,
                residual: rnorm,
            });
        }
        let Some(jac) = w.jac.as_mut() else {
            return Err(FailureCause::NonFinite);
        };
        if !factored {
            w.stats.factorizations += 1;
            jac.factor()?;
        }
        factored = false;
        for (d, r) in w.dx.iter_mut().zip(&w.res) {
            *d = -r;
        }
        solve_with_contact(jac, problem, &mut w.dx);
        let step_norm = inf_norm(&w.dx);
        if !step_norm.is_finite() {
            return Err(FailureCause::NonFinite);
        }
        let columns = problem.scales.node_columns();
        for node in w.dx.chunks_exact_mut(NODE_DOF) {
            for (d, s) in node.iter_mut().zip(&columns) {
                *d *= s;
            }
        }
        // Backtracking on the scaled residual's Euclidean norm, from an update capped at
        // MAX_UPDATE in the scaled max-norm (a guard against wild first iterates).
        let mut lambda = (MAX_UPDATE / step_norm).min(1.0);
        if let Some(contact) = problem.contact {
            let mut contact = contact.borrow_mut();
            lambda = lambda.min(contact.max_step_fraction(&w.dx));
            lambda = contact.safe_fraction(&w.dx, lambda);
        }
        for obstacle in [problem.floor, problem.clamp_bodies].into_iter().flatten() {
            lambda = lambda.min(obstacle.borrow().max_step_fraction(&w.dx));
        }
        loop {
            for ((t, x), d) in w.x_trial.iter_mut().zip(&w.x).zip(&w.dx) {
                *t = x + lambda * d;
            }
            problem.residual(&w.x_trial, &mut w.res_trial);
            let trial_norm = two_norm(&w.res_trial);
            let small = step_norm * lambda < 100.0 * tol;
            if trial_norm.is_finite() && (trial_norm <= (1.0 - 1e-4 * lambda) * rnorm || small) {
                break;
            }
            lambda *= 0.5;
            if lambda < 1e-8 {
                if rnorm < STALL_RESIDUAL * tol {
                    // The residual is at round-off: the iterate solves the step, only a
                    // near-singular matrix makes the update large (a rod at rest in
                    // equilibrium near its buckling load, whose amplitude only the
                    // second-order shortening fixes).
                    return Ok(*iterations);
                }
                return Err(FailureCause::Stalled { residual: rnorm });
            }
        }
        std::mem::swap(&mut w.x, &mut w.x_trial);
        // The line search's last residual is that of the accepted iterate.
        std::mem::swap(&mut w.res, &mut w.res_trial);
        *iterations += 1;
        // Converged: a full update below the tolerance, or updates that have stopped
        // shrinking within 1000× of it (round-off of an ill-conditioned matrix).
        let stagnant = step_norm < 1e3 * tol && step_norm > 0.5 * previous_step;
        if lambda == 1.0 && (step_norm < tol || stagnant) {
            return Ok(*iterations);
        }
        let contracting = step_norm <= CHORD_CONTRACTION * previous_step;
        previous_step = step_norm;
        if chord_switch && lambda == 1.0 && contracting {
            if let Some(done) = chord(problem, w, tol, f64::INFINITY, step_norm, true, iterations) {
                return Ok(done);
            }
            if !w.x.iter().all(|x| x.is_finite()) {
                return Err(FailureCause::NonFinite);
            }
        }
        let Some(jac) = w.jac.as_mut() else {
            return Err(FailureCause::NonFinite);
        };
        jac.assemble(problem, &w.x, &mut w.res);
        rnorm = two_norm(&w.res);
    }
}

/// Standard deviations over a step of 1 s of the thermal force and moment per length on an
/// interval of length `ds` (m) at `kt` = k_B T (J): √(2 k_B T ξ/Δs) for each drag
/// coefficient ξ of `drag` (docs/numerics.md §14.2).
pub fn thermal_strength(drag: &StokesDrag, kt: f64, ds: f64) -> (Vector3<f64>, Vector3<f64>) {
    let sd = |xi: f64| (2.0 * kt * xi / ds).sqrt();
    (
        Vector3::new(sd(drag.normal), sd(drag.normal), sd(drag.tangential)),
        Vector3::new(sd(drag.bending), sd(drag.bending), sd(drag.torsional)),
    )
}

/// Two independent standard normal deviates from two uniform ones (Box–Muller).
fn normal_pair<R: rand::Rng + ?Sized>(rng: &mut R) -> (f64, f64) {
    // 1 − u ∈ (0, 1]: the logarithm stays finite.
    let u1 = 1.0 - rand::RngExt::random::<f64>(rng);
    let u2: f64 = rand::RngExt::random(rng);
    let r = (-2.0 * u1.ln()).sqrt();
    let phase = 2.0 * std::f64::consts::PI * u2;
    (r * phase.cos(), r * phase.sin())
}

/// Newton iterations allowed to the relaxation of a start to equilibrium.
const RELAXATION_ITERATIONS: u32 = 200;

/// A line search that finds no decrease from a scaled residual below this multiple of
/// `newton_tol` has converged: the residual is at round-off (–).
const STALL_RESIDUAL: f64 = 100.0;

/// Radius of the clamps' bodies where they join the self-contact as segments (Δs > D), in
/// tube diameters (–): 1.5 D between offset clamps then leaves a surface gap of 0.75 D
/// between a rod's end and the other clamp's body, beyond the barrier's reach ĝ = D/2
/// (docs/numerics.md §13.4).
const SEGMENT_BODY_RADIUS: f64 = 0.25;

/// Largest Newton update taken at once, in scaled units (see [`Scales`]).
const MAX_UPDATE: f64 = 1e3;

/// `x += scale · dx` node by node: the scaled update `dx` to unknowns `x` in SI units.
fn add_scaled(x: &mut [f64], dx: &[f64], scales: &Scales) {
    let columns = scales.node_columns();
    for (xn, dn) in x.chunks_exact_mut(NODE_DOF).zip(dx.chunks_exact(NODE_DOF)) {
        for ((x, d), s) in xn.iter_mut().zip(dn).zip(&columns) {
            *x += d * s;
        }
    }
}

/// Largest |v_i|; NaN if any entry is not finite. Four independent lanes (a reduction the
/// compiler vectorizes), and `x · 0` summed alongside: NaN exactly when some x is NaN or ±∞.
fn inf_norm(v: &[f64]) -> f64 {
    let mut max = [0.0f64; 4];
    let mut poison = [0.0f64; 4];
    let chunks = v.chunks_exact(4);
    let rest = chunks.remainder();
    for c in chunks {
        for k in 0..4 {
            let a = c[k].abs();
            max[k] = if a > max[k] { a } else { max[k] };
            poison[k] += c[k] * 0.0;
        }
    }
    for (k, &x) in rest.iter().enumerate() {
        let a = x.abs();
        max[k] = if a > max[k] { a } else { max[k] };
        poison[k] += x * 0.0;
    }
    let largest = max.iter().fold(0.0f64, |m, &a| if a > m { a } else { m });
    largest + poison.iter().sum::<f64>()
}

/// Largest |x_i| over the velocity v and curvature κ entries of each node; NaN if any of
/// those is NaN (docs/numerics.md §11). Left out: the force, the inextensibility
/// constraint's multiplier, which near the straight rod responds to a change of shape with
/// a gain that grows without bound; and the angular velocity ω, whose fastest modes are
/// the rotary-inertia ones (~1e5 rad/s on the Table-1 grid, I ≈ 5e-11 kg m) that carry no
/// shape: the shape is κ, and ω enters it only through the compatibility rows.
fn kinematic_norm(x: &[f64]) -> f64 {
    let mut worst = 0.0f64;
    for node in x.chunks_exact(NODE_DOF) {
        for &a in node[0..3].iter().chain(&node[6..9]) {
            let a = a.abs();
            worst = if a > worst || a.is_nan() { a } else { worst };
        }
    }
    worst
}

/// The new rate of component `c` (0..9: v, ω, κ) of a node or midpoint from its new value
/// `y1`, old value `y0` and old rate `ydot0` over a step `h` (s): generalized-α's, except for
/// v and ω where they are α-level values — no rate overdamped, the backward difference with
/// unresolved inertia (docs/numerics.md §14.3, §14.3.1).
fn velocity_or_curvature_rate(
    loads: &StepLoads,
    alpha: &GeneralizedAlpha,
    c: usize,
    y1: f64,
    y0: f64,
    ydot0: f64,
    h: f64,
) -> f64 {
    if c < 6 && loads.overdamped {
        0.0
    } else if c < 6 && loads.unresolved_inertia {
        (y1 - y0) / h
    } else {
        alpha.rate(y1, y0, ydot0, h)
    }
}

/// Δt ξ_n/m from which a rod's inertia counts as unresolved by its steps (–): its velocity
/// modes then relax within a thousandth of a step, and generalized-α would flip them
/// (docs/numerics.md §14.3.1). Rods with thermal forces count as unresolved whatever the
/// ratio (the noise kicks those modes every step).
pub const UNRESOLVED_INERTIA: f64 = 1e3;

/// Euclidean norm, the merit function of the line search.
fn two_norm(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum::<f64>().sqrt()
}

impl RodSolver {
    /// A solver for `rod` starting from `state` at rest (zero rates) at time 0.
    pub fn new(
        rod: &RodParams,
        fluid: Option<Fluid>,
        numerics: &Numerics,
        state: RodState,
    ) -> Self {
        let constitutive = Constitutive::new(rod);
        let nodes = rod.intervals + 1;
        let n = NODE_DOF * nodes;
        let stokes = fluid
            .as_ref()
            .filter(|f| f.model == DragModel::Stokes)
            .map(|f| f.stokes_drag(rod.length_m, rod.diameter_m));
        let overdamped = rod.inertia_model == InertiaModel::None;
        let a = rod.reference_bending_stiffness();
        // The viscous time ξ_n L⁴/A (docs/numerics.md §14.3).
        let viscous_scales = stokes
            .as_ref()
            .map(|d| Scales::with_time(rod.length_m, a, d.normal * rod.length_m.powi(4) / a));
        let mass = rod.mass_per_length.at(0.5 * rod.length_m);
        // Inertia the scene's steps cannot resolve: the velocity modes relax in m/ξ_n, under
        // 1/UNRESOLVED_INERTIA of a step (docs/numerics.md §14.3.1).
        let unresolved_by_step = !overdamped
            && stokes
                .as_ref()
                .is_some_and(|d| numerics.dt_s * d.normal >= UNRESOLVED_INERTIA * mass);
        let scales = match (overdamped || unresolved_by_step, viscous_scales) {
            (true, Some(viscous)) => viscous,
            _ => Scales::new(rod.length_m, a, mass),
        };
        let fourth = numerics.space_order == SpaceOrder::Fourth;
        let constitutive_mid = fourth.then(|| Constitutive::at_midpoints(rod));
        let level = Level::at_rest(state, fourth);
        let loads = StepLoads {
            weight_body: Vec::new(),
            added_mass: fluid
                .as_ref()
                .map_or(0.0, |f| f.added_mass_per_length(rod.diameter_m)),
            stokes,
            thermal_force: Vec::new(),
            thermal_moment: Vec::new(),
            overdamped,
            unresolved_inertia: unresolved_by_step,
        };
        RodSolver {
            loads,
            weight: Vec::new(),
            ends: Ends::default(),
            relaxed_end_motion: (Vector3::zeros(), Vector3::zeros()),
            constitutive,
            constitutive_mid,
            mid_new: vec![[0.0; NODE_DOF]; if fourth { rod.intervals } else { 0 }],
            ds: rod.ds(),
            diameter_m: rod.diameter_m,
            fluid,
            numerics: numerics.clone(),
            alpha: GeneralizedAlpha::new(numerics.rho_inf),
            scales,
            base_scales: scales,
            viscous_scales,
            unresolved_by_step,
            backup: level.clone(),
            step_start: level.clone(),
            level,
            local_error: f64::NAN,
            estimate_error: numerics.is_adaptive(),
            y0: vec![[0.0; 9]; nodes],
            flow_body: vec![Vector3::zeros(); nodes - 1],
            flow_body_nodes: vec![Vector3::zeros(); nodes],
            flow_body_mid: vec![Vector3::zeros(); if fourth { rod.intervals } else { 0 }],
            weight_body_mid: Vec::new(),
            contact: None,
            floor: None,
            clamp_bodies: None,
            thermal_strength: None,
            work: NewtonWork {
                x: vec![0.0; n],
                x_trial: vec![0.0; n],
                dx: vec![0.0; n],
                res: vec![0.0; n],
                res_trial: vec![0.0; n],
                jac: Some(NewtonMatrix::new(numerics.linear_solver, rod.intervals)),
                factored_for: None,
                factor_slack: if numerics.is_adaptive() {
                    ADAPTIVE_FACTOR_SLACK
                } else {
                    0.0
                },
                stats: SolverStats::default(),
            },
        }
    }

    /// The state at the current time level.
    pub fn state(&self) -> &RodState {
        &self.level.state
    }

    /// Current time (s).
    pub fn time(&self) -> f64 {
        self.level.time_s
    }

    /// The sampled constitutive law.
    pub fn constitutive(&self) -> &Constitutive {
        &self.constitutive
    }

    /// Changes the tension–torsion coupling C5 (1/N) from the next step on.
    pub fn set_coupling_c5(&mut self, c5: f64) {
        self.constitutive.c5 = c5;
        if let Some(mid) = &mut self.constitutive_mid {
            mid.c5 = c5;
        }
    }

    /// Sets gravity `g` (m/s², inertial): each node then carries its net weight per length
    /// (m − ρ_f πD²/4) g (eq. 25; ρ_f = 0 without a fluid). A zero `g` removes gravity.
    /// Takes effect once [`RodSolver::set_frames`] has given the frames.
    pub fn set_gravity(&mut self, g: &Vector3<f64>, diameter_m: f64) {
        if *g == Vector3::zeros() {
            self.weight.clear();
            self.loads.weight_body.clear();
            self.weight_body_mid.clear();
            return;
        }
        let displaced = self
            .fluid
            .as_ref()
            .map_or(0.0, |f| f.displaced_mass_per_length(diameter_m));
        self.weight = self
            .constitutive
            .mass
            .iter()
            .map(|m| g * (m - displaced))
            .collect();
        self.loads.weight_body = self.weight.clone();
        if self.constitutive_mid.is_some() {
            self.weight_body_mid = vec![Vector3::zeros(); self.weight.len() - 1];
        }
        Self::to_midpoints(&self.loads.weight_body, &mut self.weight_body_mid);
    }

    /// Fourth-order rows: `nodal` values (body components, smooth in s) at the interval
    /// midpoints into `mid`, by the cubic through four neighbouring nodes
    /// ([`midpoint_stencil`]), once per change so that the step's residuals need not
    /// interpolate them each time. Nothing where `mid` is empty (the box rows, or no
    /// weight).
    fn to_midpoints(nodal: &[Vector3<f64>], mid: &mut [Vector3<f64>]) {
        let intervals = mid.len();
        for (e, m) in mid.iter_mut().enumerate() {
            *m = midpoint_stencil(intervals, e)
                .iter()
                .map(|&(j, w)| nodal[j] * w)
                .sum();
        }
    }

    /// Gives the frames of the current level (from the reconstruction) to the loads that
    /// need them: the weight in body components, L_j (m − ρ_f πD²/4) g.
    pub fn set_frames(&mut self, centerline: &Centerline) {
        for ((b, w), frame) in self
            .loads
            .weight_body
            .iter_mut()
            .zip(&self.weight)
            .zip(&centerline.frames)
        {
            *b = frame * w;
        }
        Self::to_midpoints(&self.loads.weight_body, &mut self.weight_body_mid);
    }

    /// Sets the end conditions of both ends (the fixed clamp at s = 0 and the moving end).
    pub fn set_ends(&mut self, ends: Ends) {
        self.ends = ends;
    }

    /// The end conditions.
    pub fn ends(&self) -> Ends {
        self.ends
    }

    /// Displacement (body components, m) and rotation vector (rad) of node 0 over the last
    /// [`RodSolver::relax_to_equilibrium`] step (zero for a fixed clamp): what a moving
    /// s = 0 end's pose must be advanced by.
    pub fn relaxed_end_motion(&self) -> (Vector3<f64>, Vector3<f64>) {
        self.relaxed_end_motion
    }

    /// The fluid, if the scene has one.
    pub fn fluid(&self) -> Option<&Fluid> {
        self.fluid.as_ref()
    }

    /// Sets the far-field flow for the next step from inertial node velocities `flow`
    /// (m/s), rotating it into the body frame predicted at the step's α level from the
    /// current frames of `centerline`.
    pub fn set_flow(&mut self, centerline: &Centerline, flow: &[Vector3<f64>], h: f64) {
        let lead = self.alpha.alpha_f * h;
        let mut prev = Vector3::zeros();
        for (j, u) in flow.iter().enumerate() {
            let w = self.level.state.nodes[j].w;
            let frame = exp_so3(&(-w * lead)) * centerline.frames[j];
            let body = frame * u;
            self.flow_body_nodes[j] = body;
            if j > 0 {
                self.flow_body[j - 1] = (prev + body) * 0.5;
            }
            prev = body;
        }
        Self::to_midpoints(&self.flow_body_nodes, &mut self.flow_body_mid);
    }

    /// Sets a zero far-field flow for the next step.
    pub fn clear_flow(&mut self) {
        self.flow_body.fill(Vector3::zeros());
        self.flow_body_nodes.fill(Vector3::zeros());
        self.flow_body_mid.fill(Vector3::zeros());
    }

    /// Turns self-contact on with `model`, or off with `None`.
    pub fn set_contact(&mut self, model: Option<ContactModel>) {
        let nodes = self.level.state.nodes.len();
        self.contact = model.map(|m| RefCell::new(ContactStep::new(m, nodes)));
    }

    /// Puts a floor under the rod with `model`, or takes it away with `None`.
    pub fn set_floor(&mut self, model: Option<FloorModel>) {
        let nodes = self.level.state.nodes.len();
        self.floor = model.map(|m| RefCell::new(FloorStep::new(m, nodes)));
    }

    /// The floor contact of the last step, if there is a floor.
    pub fn floor(&self) -> Option<std::cell::Ref<'_, FloorStep>> {
        self.floor.as_ref().map(RefCell::borrow)
    }

    /// Gives the clamps `bodies` the tube cannot pass through, or takes them away with
    /// `None`. Each step places them at the ends of the rod's shape (its clamps). On a grid
    /// no coarser than the tube (Δs ≤ D) each node keeps off them through its own barrier
    /// ([`FloorStep::for_clamp_bodies`]); on a coarser one, where a segment can straddle a
    /// body with both nodes outside it, the bodies join the self-contact as fixed chains of
    /// segments ([`ContactStep::with_clamp_bodies`]). Call after [`RodSolver::set_contact`].
    pub fn set_clamp_bodies(&mut self, bodies: Option<ClampBodies>) {
        let nodes = self.level.state.nodes.len();
        self.clamp_bodies = None;
        let Some(b) = bodies else {
            if let Some(contact) = self.contact.as_mut() {
                let model = ContactModel {
                    obstacles: Default::default(),
                    ..contact.get_mut().model
                };
                *contact = RefCell::new(ContactStep::new(model, nodes));
            }
            return;
        };
        match self.contact.as_mut() {
            Some(contact) if !b.held_on_nodes(self.ds) => {
                // Thinner than on nodes (D/4, not D/2): between clamps offset by 1.5 D a
                // rod's end segments run parallel to the other clamp's body, and at D/2 they
                // would sit at the barrier's reach, pressed for the rest of the run.
                let model = contact.get_mut().model;
                let b = b.with_radius(SEGMENT_BODY_RADIUS * b.barrier.diameter_m);
                *contact = RefCell::new(ContactStep::with_clamp_bodies(model, nodes, b));
            }
            _ => {
                self.clamp_bodies = Some(RefCell::new(FloorStep::for_clamp_bodies(b, nodes)));
            }
        }
    }

    /// The clamps' bodies, whichever step keeps the tube off them; `None` without bodies.
    pub fn clamp_body_geometry(&self) -> Option<ClampBodies> {
        if let Some(step) = &self.clamp_bodies {
            return step.borrow().clamp_bodies().copied();
        }
        self.contact
            .as_ref()
            .and_then(|c| c.borrow().clamp_bodies().copied())
    }

    /// The first pair of pieces of the tube (or of the tube and a clamp body) that pass
    /// through each other on the straight motion of the nodes from `from` to `to` (m);
    /// `None` with contact off ([`ContactStep::path_crossing`]).
    pub fn contact_crossing(
        &self,
        from: &[Vector3<f64>],
        to: &[Vector3<f64>],
    ) -> Option<crate::contact::sweep::Crossing> {
        self.contact
            .as_ref()
            .and_then(|c| c.borrow_mut().path_crossing(from, to))
    }

    /// The clamp bodies' contact of the last step, if the clamps have bodies.
    pub fn clamp_bodies(&self) -> Option<std::cell::Ref<'_, FloorStep>> {
        self.clamp_bodies.as_ref().map(RefCell::borrow)
    }

    /// Turns thermal (Langevin) forces on at `kt` = k_B T (J), or off with 0: each step's
    /// force and moment per length on each interval are then drawn by
    /// [`RodSolver::draw_thermal`]. Needs the Stokes drag (their strength is set by it,
    /// docs/numerics.md §14.2); without it nothing is turned on.
    pub fn set_thermal(&mut self, kt: f64) {
        let intervals = self.level.state.nodes.len() - 1;
        match (&self.loads.stokes, kt > 0.0) {
            (Some(d), true) => {
                let (force_sd, moment_sd) = thermal_strength(d, kt, self.ds);
                self.thermal_strength = Some((force_sd, moment_sd));
                // The velocities' response to the noise over a step Δt: σ/(ξ √Δt).
                let per_step = 1.0 / self.numerics.dt_s.sqrt();
                // With inertia the white noise kicks every velocity mode, h ξ/m ~ 1e5–1e7
                // beyond what the step resolves: those are damped within the step. Either
                // way the rod's dynamics are the overdamped ones, on the viscous time's
                // scales (docs/numerics.md §14.3.1).
                self.loads.unresolved_inertia = !self.loads.overdamped;
                let viscous = self.viscous_scales.unwrap_or(self.base_scales);
                self.scales = viscous.with_velocities(
                    force_sd.x / d.normal * per_step,
                    moment_sd.x / d.bending * per_step,
                );
                self.loads.thermal_force = vec![Vector3::zeros(); intervals];
                self.loads.thermal_moment = vec![Vector3::zeros(); intervals];
            }
            _ => {
                if self.thermal_strength.is_some() {
                    // The rates are the last kicks' (docs/numerics.md §14.4): the rod goes on
                    // from its shape at rest. Its velocities fall from the kicks' size to the
                    // drift's in the next step, a change the raised scales keep within
                    // Newton's reach: they stay.
                    self.level.forget_rates();
                } else {
                    self.scales = self.base_scales;
                }
                self.thermal_strength = None;
                self.loads.thermal_force = Vec::new();
                self.loads.thermal_moment = Vec::new();
                self.loads.unresolved_inertia = self.unresolved_by_step;
            }
        }
    }

    /// Whether thermal forces act.
    pub fn thermal(&self) -> bool {
        self.thermal_strength.is_some()
    }

    /// Draws the thermal force and moment of the next step of length `h` (s) on every
    /// interval: body components, each an independent normal deviate with variance
    /// 2 k_B T ξ/(Δs h), ξ the drag coefficient of that component (the mean of white noise
    /// of power 4 k_B T ξ over the interval and the step; docs/numerics.md §14.2). Six
    /// normal deviates per interval from `rng`, in interval order. Nothing without thermal
    /// forces.
    pub fn draw_thermal<R: rand::Rng + ?Sized>(&mut self, rng: &mut R, h: f64) {
        let Some((force_sd, moment_sd)) = self.thermal_strength else {
            return;
        };
        let per_step = 1.0 / h.sqrt();
        for (f, m) in self
            .loads
            .thermal_force
            .iter_mut()
            .zip(self.loads.thermal_moment.iter_mut())
        {
            let (a, b) = normal_pair(rng);
            let (c, d) = normal_pair(rng);
            let (e, g) = normal_pair(rng);
            *f = Vector3::new(a, b, c).component_mul(&force_sd) * per_step;
            *m = Vector3::new(d, e, g).component_mul(&moment_sd) * per_step;
        }
    }

    /// Makes `pairs` the active contact pairs (self-contact on; nothing otherwise): a failed
    /// step gives back the contacts of the state it keeps ([`ContactStep::restore_active`]).
    pub fn restore_contacts(&mut self, pairs: &[crate::contact::ContactPair]) {
        if let Some(c) = &self.contact {
            c.borrow_mut().restore_active(pairs);
        }
    }

    /// The self-contact of the last step, if on.
    pub fn contact(&self) -> Option<std::cell::Ref<'_, ContactStep>> {
        self.contact.as_ref().map(RefCell::borrow)
    }

    /// The smallest surface gap of the tube (m) at the node `positions` (m) among the
    /// candidate pairs of the last step; `None` with contact off.
    pub fn contact_min_gap(&self, positions: &[Vector3<f64>]) -> Option<f64> {
        self.contact
            .as_ref()
            .map(|c| c.borrow().min_gap_at(positions))
    }

    /// Prepares the contact of the next step of length `h` (s) from the rod's current shape
    /// `centerline` (positions from the fixed end, m) and the current velocities: finds the
    /// candidate pairs for the motion the step can make, and whether the floor is in
    /// reach. Does nothing with contact off and no floor.
    pub fn begin_contact_step(&mut self, centerline: &Centerline, h: f64) {
        let nodes = &self.level.state.nodes;
        // The ends are held by their clamps: each body leaves its clamp along the end
        // tangent, away from the rod (the tangent is the third row of L).
        let last = centerline.positions.len() - 1;
        let tangent = |i: usize| centerline.frames[i].row(2).transpose();
        let (outward0, outward1) = (-tangent(0), tangent(last));
        let ends = [&centerline.positions[0], &centerline.positions[last]];
        if let Some(bodies) = self.clamp_bodies.as_mut() {
            let bodies = bodies.get_mut();
            bodies.place_clamp_body(0, ends[0], &outward0);
            bodies.place_clamp_body(1, ends[1], &outward1);
        }
        if let Some(contact) = self.contact.as_mut() {
            contact
                .get_mut()
                .place_clamp_bodies(ends, [&outward0, &outward1]);
        }
        for obstacle in [self.floor.as_mut(), self.clamp_bodies.as_mut()]
            .into_iter()
            .flatten()
        {
            obstacle.get_mut().begin_step(
                &centerline.positions,
                &centerline.frames,
                |i| (nodes[i].v, nodes[i].w),
                h,
            );
        }
        let Some(contact) = self.contact.as_mut() else {
            return;
        };
        contact.get_mut().begin_step(
            &centerline.positions,
            &centerline.frames,
            |i| (nodes[i].v, nodes[i].w),
            h,
        );
    }

    fn problem(&self, h: f64, clamp: &ClampMotion) -> StepProblem<'_> {
        StepProblem {
            constitutive: &self.constitutive,
            ds: self.ds,
            diameter_m: self.diameter_m,
            fluid: self
                .fluid
                .as_ref()
                .filter(|f| f.model == DragModel::Morison),
            flow_body: &self.flow_body,
            flow_body_nodes: &self.flow_body_nodes,
            contact: self.contact.as_ref(),
            floor: self.floor.as_ref(),
            clamp_bodies: self.clamp_bodies.as_ref(),
            y0: &self.y0,
            ydot0: &self.level.rates,
            alpha: self.alpha,
            h,
            clamp_velocity: clamp.velocity,
            clamp_angular_velocity: clamp.angular_velocity,
            clamp_axial_free: clamp.axial_free,
            scales: self.scales,
            loads: &self.loads,
            ends: Ends {
                fixed: self.ends.fixed,
                moving: if clamp.axial_free && self.ends.moving == EndCondition::Clamp {
                    EndCondition::Sliding
                } else {
                    self.ends.moving
                },
            },
            midpoints: self.constitutive_mid.as_ref().map(|c| Midpoints {
                constitutive: c,
                y0: &self.level.mid,
                ydot0: &self.level.mid_rates,
                flow: &self.flow_body_mid,
                weight: &self.weight_body_mid,
            }),
        }
    }

    /// Scaled residual of a step of length `h` at unknowns `x` (for tests and diagnostics).
    pub fn step_residual(&mut self, h: f64, clamp: &ClampMotion, x: &[f64], out: &mut [f64]) {
        self.load_old_level();
        self.problem(h, clamp).residual(x, out);
    }

    /// Scaled residual and banded Jacobian of a step at `x` (for tests and diagnostics).
    pub fn step_jacobian(
        &mut self,
        h: f64,
        clamp: &ClampMotion,
        x: &[f64],
        out: &mut [f64],
    ) -> BandedMatrix {
        self.load_old_level();
        let mut jac = BandedMatrix::new(x.len(), BANDWIDTH, BANDWIDTH);
        self.problem(h, clamp)
            .residual_and_jacobian(x, out, &mut jac);
        jac
    }

    /// Scaled residual and Jacobian of a step at `x` into caller-owned storage (for
    /// benchmarks: no allocation): a [`BandedMatrix`] of order `x.len()` and bandwidths
    /// [`BANDWIDTH`], or an [`AbdMatrix`] of the rod's intervals.
    pub fn assemble_into<M: JacobianSink>(
        &mut self,
        h: f64,
        clamp: &ClampMotion,
        x: &[f64],
        out: &mut [f64],
        jac: &mut M,
    ) {
        self.load_old_level();
        self.problem(h, clamp).residual_and_jacobian(x, out, jac);
    }

    /// Scale of unknown `i` of the global vector (SI units per scaled unit).
    pub fn unknown_scale(&self, i: usize) -> f64 {
        self.scales.column(i % NODE_DOF)
    }

    fn load_old_level(&mut self) {
        for (y, n) in self.y0.iter_mut().zip(&self.level.state.nodes) {
            y[0..3].copy_from_slice(n.v.as_slice());
            y[3..6].copy_from_slice(n.w.as_slice());
            y[6..9].copy_from_slice(n.k.as_slice());
        }
    }

    /// Advances the state by one step `h` (s) with the clamp motion `clamp`. On failure the
    /// state is unchanged. Returns the Newton iterations used.
    pub fn advance(&mut self, h: f64, clamp: &ClampMotion) -> Result<u32, FailureCause> {
        self.load_old_level();
        let mut work = std::mem::take(&mut self.work);
        // Where the motion changes abruptly (the clamp starting, a snap) the quadratic term
        // can overshoot: then the linear predictor is tried before the caller halves the step.
        // The change of the rates over the last step is extrapolated only over steps it can
        // speak for (docs/numerics.md §5).
        let quadratic = self.numerics.quadratic_predictor
            && self
                .level
                .h_last
                .is_none_or(|h_last| h <= QUADRATIC_REACH * h_last);
        let predictors: &[bool] = if quadratic { &[true, false] } else { &[false] };
        let mut result = Err(FailureCause::NonFinite);
        for &quadratic in predictors {
            self.predict(h, quadratic, &mut work.x);
            if let Some(contact) = &self.contact {
                contact
                    .borrow_mut()
                    .make_path_safe(&mut work.x, h, self.alpha.gamma);
            }
            result = newton(
                &self.problem(h, clamp),
                &mut work,
                self.numerics.newton_tol,
                self.numerics.max_newton_iters,
                self.numerics.reuse_factors,
            );
            if result.is_ok() {
                break;
            }
        }
        if result.is_ok() {
            if self.estimate_error {
                self.local_error = self.error_estimate(&self.problem(h, clamp), &mut work);
            }
            if self.constitutive_mid.is_some() {
                let mut mid_new = std::mem::take(&mut self.mid_new);
                self.problem(h, clamp)
                    .midpoint_unknowns(&work.x, &mut mid_new);
                self.mid_new = mid_new;
            }
            self.commit(h, &work.x);
        }
        self.work = work;
        result
    }

    /// Whether each step estimates its local error ([`RodSolver::local_error`]) and keeps
    /// LU factors across steps of slightly different lengths: on for adaptive steps, off
    /// for fixed ones (which then run exactly as without it).
    pub fn set_adaptive(&mut self, on: bool) {
        self.estimate_error = on;
        self.work.factor_slack = if on { ADAPTIVE_FACTOR_SLACK } else { 0.0 };
    }

    /// The local error estimate of the last step taken by [`RodSolver::advance`] while
    /// [`RodSolver::set_adaptive`] is on (NaN before), scaled like the unknowns
    /// (docs/numerics.md §11) (–).
    pub fn local_error(&self) -> f64 {
        self.local_error
    }

    /// The local error estimate of a converged step `h` whose unknowns are in `w.x`, before
    /// it is committed (docs/numerics.md §11). The raw estimate is the difference between
    /// the converged (v, ω, κ) and their quadratic extrapolation from the history: exactly
    /// γh²(a¹ − a⁰), a¹ and a⁰ the mean rate changes of this and the last step, scaled by
    /// 2h/(h + h₋₁) to ≈ γh³ y‴. Without history (the first step) the extrapolation is
    /// linear and the estimate O(h²): the controller starts cautiously. The raw estimate is
    /// then filtered by the Newton matrix J = (α_m/γh) M + K: ẽ = J⁻¹ (α_m/γh) M e, which
    /// leaves resolved components as they are, damps those the step does not resolve
    /// (stiff, |hλ| ≫ 1, and damped by ρ∞ < 1) and makes the estimate satisfy the
    /// linearized constraints, with the force's response included. Returned in the
    /// scaled max-norm.
    fn error_estimate(&self, problem: &StepProblem<'_>, w: &mut NewtonWork) -> f64 {
        let ga = self.alpha;
        let h = problem.h;
        let lv = &self.level;
        // For a step cut far below the last accepted one this falls as h³/h₋₁, which is
        // right only where the last step's rate change belongs to a smooth solution
        // (docs/numerics.md §11: flooring it at 1 cost more than it gained).
        let midpoint_scale = match lv.h_last {
            Some(h_last) => 2.0 * h / (h + h_last),
            None => 1.0,
        };
        for j in 0..lv.state.nodes.len() {
            let x = &w.x[NODE_DOF * j..NODE_DOF * (j + 1)];
            let e = &mut w.dx[NODE_DOF * j..NODE_DOF * (j + 1)];
            for c in 0..9 {
                let old_rate = lv.rates[j][c];
                let new_rate = ga.rate(x[c], self.y0[j][c], old_rate, h);
                let change = (new_rate - old_rate) / h - lv.accel[j][c];
                e[c] = ga.gamma * h * h * change * midpoint_scale;
            }
            e[9..12].fill(0.0);
        }
        let Some(jac) = w.jac.as_ref() else {
            return f64::NAN;
        };
        problem.inertial_times(&w.dx, &mut w.res);
        solve_with_contact(jac, problem, &mut w.res);
        kinematic_norm(&w.res)
    }

    /// Writes the predictor of a step `h` into `x`: the old level advanced with the old
    /// rates, plus (`quadratic`) the second-order terms from the change of the rates over the
    /// last step — for (v, ω, κ) the scheme's own γh²ÿ, for the α-level force the quadratic
    /// through its last three values. On smooth motion this leaves an O(h³) error for the
    /// chord iterations to remove instead of O(h²).
    fn predict(&self, h: f64, quadratic: bool, x_all: &mut [f64]) {
        let gamma_h2 = self.alpha.gamma * h * h;
        let f_curve = match (self.level.f_alpha_time, self.level.f_alpha_time_prev) {
            (Some(t1), Some(t0)) if quadratic => h * (h + (t1 - t0)),
            _ => 0.0,
        };
        // Under white noise the rates carry no information about the next step: a thermal
        // step starts from the old level, its force from the last α-level force (the last
        // step's change of the force is the last kick's, and extrapolating it would add
        // that kick again; docs/numerics.md §14.4).
        let thermal = self.thermal();
        let rate_h = if thermal { 0.0 } else { h };
        for j in 0..self.level.state.nodes.len() {
            let x = &mut x_all[NODE_DOF * j..NODE_DOF * (j + 1)];
            for (c, xc) in x[0..9].iter_mut().enumerate() {
                *xc = self.y0[j][c] + rate_h * self.level.rates[j][c];
                if quadratic && rate_h > 0.0 {
                    *xc += gamma_h2 * self.level.accel[j][c];
                }
            }
            let f_guess = if thermal {
                self.level.f_alpha[j]
            } else {
                self.level.f_alpha[j]
                    + self.level.f_alpha_rate[j] * h
                    + self.level.f_alpha_accel[j] * f_curve
            };
            x[9..12].copy_from_slice(f_guess.as_slice());
        }
    }

    /// Makes the generalized-α history consistent with the initial state: the rates of
    /// (v, ω, κ) and the force are taken from one tiny backward-Euler step (h₀ = 1e-3 Δt),
    /// whose new-level rates equal ẏ(0) to O(h₀) (a smaller h₀ would amplify the Newton
    /// tolerance into the rates); the state itself is left at t = 0. For a
    /// rod in equilibrium this gives zero rates; for a rod released out of equilibrium it
    /// gives its initial accelerations, without which the first steps lose an order.
    pub fn start_consistently(&mut self, clamp: &ClampMotion) -> Result<(), FailureCause> {
        let saved_alpha = self.alpha;
        let saved_state = self.level.state.clone();
        let saved_mid = self.level.mid.clone();
        self.alpha = GeneralizedAlpha {
            alpha_f: 1.0,
            alpha_m: 1.0,
            gamma: 1.0,
        };
        let h0 = 1e-3 * self.numerics.dt_s;
        // Fourth-order rows: midpoints interpolated at rest match the nodes only to O(Δs⁴),
        // and that mismatch over h₀ would be taken for a rate. A first tiny step makes them
        // consistent (the rows' own midpoints); the rates come from a second one, and the
        // start is the first step's level moved back by h₀ times those rates
        // (docs/numerics.md §3.1).
        let mut first = None;
        let mut result = Ok(0);
        if !saved_mid.is_empty() {
            result = self.advance(h0, clamp);
            if result.is_ok() {
                first = Some(self.level.clone());
            }
        }
        if result.is_ok() {
            result = self.advance(h0, clamp);
        }
        self.alpha = saved_alpha;
        if result.is_ok() {
            let forces: Vec<Vector3<f64>> = self.level.state.nodes.iter().map(|n| n.f).collect();
            match first {
                None => self.level.state = saved_state,
                Some(first) => {
                    let back = |y: &mut [f64], rate: &[f64; 9]| {
                        for (v, r) in y.iter_mut().zip(rate) {
                            *v -= h0 * r;
                        }
                    };
                    self.level.state = first.state;
                    for (node, rate) in self.level.state.nodes.iter_mut().zip(&self.level.rates) {
                        let mut y = node.to_array();
                        back(&mut y[0..9], rate);
                        node.v = Vector3::new(y[0], y[1], y[2]);
                        node.w = Vector3::new(y[3], y[4], y[5]);
                        node.k = Vector3::new(y[6], y[7], y[8]);
                    }
                    self.level.mid = first.mid;
                    for (m, rate) in self.level.mid.iter_mut().zip(&self.level.mid_rates) {
                        back(m, rate);
                    }
                }
            }
            for (node, f) in self.level.state.nodes.iter_mut().zip(&forces) {
                node.f = *f;
            }
            self.level.f_alpha = forces;
            self.level.f_alpha_rate.fill(Vector3::zeros());
            self.level.f_alpha_accel.fill(Vector3::zeros());
            self.level.accel.iter_mut().for_each(|a| *a = [0.0; 9]);
            self.level.f_alpha_time = None;
            self.level.f_alpha_time_prev = None;
            self.level.h_last = None;
            self.level.time_s = 0.0;
        } else {
            self.level.state = saved_state;
            self.level.mid = saved_mid;
            self.level.rates.iter_mut().for_each(|r| *r = [0.0; 9]);
            self.level.mid_rates.iter_mut().for_each(|r| *r = [0.0; 9]);
            self.level.accel.iter_mut().for_each(|a| *a = [0.0; 9]);
            self.level.h_last = None;
            self.level.time_s = 0.0;
        }
        result.map(|_| ())
    }

    /// Moves the state at rest to a static equilibrium between its clamps held where they
    /// are: one backward-Euler step (α_f = α_m = γ = 1) so long (`span_s`, s) that the
    /// inertia and drag terms, O(1/h) and O(1/h²) of the shape change, vanish against the
    /// elastic ones, leaving the static rows (docs/numerics.md §11). The rates, the force
    /// history and the time are then reset (the rod at rest in equilibrium at t = 0, with
    /// the step's force); the velocities are set to zero. On failure the state is unchanged.
    pub fn relax_to_equilibrium(&mut self, span_s: f64) -> Result<u32, FailureCause> {
        let saved_alpha = self.alpha;
        self.save_level();
        self.alpha = GeneralizedAlpha {
            alpha_f: 1.0,
            alpha_m: 1.0,
            gamma: 1.0,
        };
        let estimate = self.estimate_error;
        self.estimate_error = false;
        // Near the buckling load the matrix is nearly singular and Newton converges slowly.
        let iterations = self.numerics.max_newton_iters;
        self.numerics.max_newton_iters = iterations.max(RELAXATION_ITERATIONS);
        let result = self.advance(span_s, &ClampMotion::default());
        self.numerics.max_newton_iters = iterations;
        self.alpha = saved_alpha;
        self.estimate_error = estimate;
        self.work.factored_for = None;
        match result {
            Ok(iterations) => {
                let relaxed = self.level.state.clone();
                let relaxed_mid = self.level.mid.clone();
                let n0 = relaxed.nodes[0];
                self.relaxed_end_motion = (n0.v * span_s, n0.w * span_s);
                self.restore_level();
                for (node, r) in self.level.state.nodes.iter_mut().zip(&relaxed.nodes) {
                    *node = NodeState {
                        v: Vector3::zeros(),
                        w: Vector3::zeros(),
                        k: r.k,
                        f: r.f,
                    };
                }
                let mut level = Level::at_rest(self.level.state.clone(), !relaxed_mid.is_empty());
                for (m, r) in level.mid.iter_mut().zip(&relaxed_mid) {
                    m[6..9].copy_from_slice(&r[6..9]);
                }
                self.level.copy_from(&level);
                Ok(iterations)
            }
            Err(cause) => {
                self.restore_level();
                Err(cause)
            }
        }
    }

    /// Takes the converged unknowns in `x` as the new time level.
    fn commit(&mut self, h: f64, x_new: &[f64]) {
        let ga = self.alpha;
        let t_new = self.level.time_s + h;
        let tau = self.level.time_s + ga.alpha_f * h;
        for j in 0..self.level.state.nodes.len() {
            let x = &x_new[NODE_DOF * j..NODE_DOF * (j + 1)];
            for (c, rate) in self.level.rates[j].iter_mut().enumerate() {
                let new =
                    velocity_or_curvature_rate(&self.loads, &ga, c, x[c], self.y0[j][c], *rate, h);
                self.level.accel[j][c] = (new - *rate) / h;
                *rate = new;
            }
            let f_new = Vector3::new(x[9], x[10], x[11]);
            // The force lives at the α level; extrapolate linearly to the new level from the
            // previous step's α-level force (second order; no error is fed back).
            let rate = match self.level.f_alpha_time {
                Some(tau_prev) if tau - tau_prev > 0.0 => {
                    (f_new - self.level.f_alpha[j]) / (tau - tau_prev)
                }
                _ => Vector3::zeros(),
            };
            self.level.f_alpha_accel[j] = match self.level.f_alpha_time_prev {
                Some(tau_pp) if tau - tau_pp > 0.0 => {
                    (rate - self.level.f_alpha_rate[j]) / (tau - tau_pp)
                }
                _ => Vector3::zeros(),
            };
            self.level.f_alpha_rate[j] = rate;
            let f_at_new = f_new + rate * (t_new - tau);
            self.level.f_alpha[j] = f_new;
            self.level.state.nodes[j] = NodeState {
                v: Vector3::new(x[0], x[1], x[2]),
                w: Vector3::new(x[3], x[4], x[5]),
                k: Vector3::new(x[6], x[7], x[8]),
                f: f_at_new,
            };
        }
        for ((y, rate), x) in self
            .level
            .mid
            .iter_mut()
            .zip(self.level.mid_rates.iter_mut())
            .zip(&self.mid_new)
        {
            for c in 0..9 {
                let new = velocity_or_curvature_rate(&self.loads, &ga, c, x[c], y[c], rate[c], h);
                rate[c] = new;
                y[c] = x[c];
            }
        }
        self.level.f_alpha_time_prev = self.level.f_alpha_time;
        self.level.f_alpha_time = Some(tau);
        self.level.h_last = Some(h);
        self.level.time_s = t_new;
    }

    /// Node `j` of the level saved by [`RodSolver::save_level`] (the start of a step just
    /// taken after saving).
    pub fn saved_node(&self, j: usize) -> NodeState {
        self.backup.state.nodes[j]
    }

    /// The state of the level saved by [`RodSolver::save_level`].
    pub fn saved_state(&self) -> &RodState {
        &self.backup.state
    }

    /// Saves the current level (no allocation), to come back to with
    /// [`RodSolver::restore_level`].
    pub fn save_level(&mut self) {
        self.backup.copy_from(&self.level);
    }

    /// Returns to the level saved by [`RodSolver::save_level`] (undoes accepted steps).
    pub fn restore_level(&mut self) {
        self.level.copy_from(&self.backup);
    }

    /// Saves the current level as the start of a caller's step (no allocation), apart from
    /// [`RodSolver::save_level`]'s, to come back to with [`RodSolver::restore_step_start`].
    pub fn save_step_start(&mut self) {
        self.step_start.copy_from(&self.level);
    }

    /// Returns to the level saved by [`RodSolver::save_step_start`].
    pub fn restore_step_start(&mut self) {
        self.level.copy_from(&self.step_start);
    }

    /// Applies a position-level correction `correct` to the node values of the current
    /// level (the closure projection of [`super::closure`]); the rates and the force
    /// history are kept, so the next step starts from the corrected state.
    /// With fourth-order rows, each midpoint's curvature moves by the cubic through four
    /// neighbouring nodes' corrections ([`midpoint_stencil`]).
    pub fn correct_state<R>(&mut self, correct: impl FnOnce(&mut [NodeState]) -> R) -> R {
        if self.level.mid.is_empty() {
            return correct(&mut self.level.state.nodes);
        }
        // The old-level work array holds the curvature before the correction (it is
        // reloaded at the start of every step).
        for (y, n) in self.y0.iter_mut().zip(&self.level.state.nodes) {
            y[6..9].copy_from_slice(n.k.as_slice());
        }
        let result = correct(&mut self.level.state.nodes);
        let nodes = &self.level.state.nodes;
        let intervals = self.level.mid.len();
        for (e, m) in self.level.mid.iter_mut().enumerate() {
            for (j, w) in midpoint_stencil(intervals, e) {
                for c in 0..3 {
                    m[6 + c] += w * (nodes[j].k[c] - self.y0[j][6 + c]);
                }
            }
        }
        result
    }

    /// Sets the curvature at the interval midpoints of the current level (fourth-order rows;
    /// nothing otherwise) from `kappa(e)`, the curvature at the midpoint of interval `e`
    /// (1/m, body): a start given as a function of s is then sampled exactly there instead of
    /// interpolated from the nodes.
    pub fn set_midpoint_curvature(&mut self, kappa: impl Fn(usize) -> Vector3<f64>) {
        for (e, m) in self.level.mid.iter_mut().enumerate() {
            m[6..9].copy_from_slice(kappa(e).as_slice());
        }
    }

    /// Total energy of the current level in the quadrature of the rows (J): the box
    /// scheme's ([`crate::observe::box_energy`], which it conserves at ρ∞ = 1 without drag),
    /// or at fourth order Simpson's rule with the midpoints ([`crate::observe::simpson_energy`]).
    pub fn scheme_energy(&self) -> f64 {
        match &self.constitutive_mid {
            Some(mid_law) => crate::observe::simpson_energy(
                &self.level.state,
                &self.level.mid,
                &self.constitutive,
                mid_law,
                self.ds,
            ),
            None => crate::observe::box_energy(&self.level.state, &self.constitutive, self.ds),
        }
    }

    /// Work counters of the Newton iteration so far.
    pub fn stats(&self) -> SolverStats {
        self.work.stats
    }

    /// Grid spacing Δs (m).
    pub fn ds(&self) -> f64 {
        self.ds
    }

    /// The generalized-α weights in use.
    pub fn alpha(&self) -> GeneralizedAlpha {
        self.alpha
    }

    /// The unknown vector a step would start from (the current level), for tests.
    pub fn current_unknowns(&self) -> Vec<f64> {
        let mut x = vec![0.0; NODE_DOF * self.level.state.nodes.len()];
        for (j, n) in self.level.state.nodes.iter().enumerate() {
            let a = n.to_array();
            x[NODE_DOF * j..NODE_DOF * (j + 1)].copy_from_slice(&a);
        }
        x
    }
}
