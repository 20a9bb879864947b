//! A running simulation: the scene, the solver state, the moving clamp driven by live
//! loading targets (or a sweep protocol), the disturbance flow, and the observables.
//!
//! Boundary conditions (paper §4.1): the clamp at s = 0 is fixed; the clamp at s = L
//! translates along the axis through both clamps at the loading rate and turns about its
//! own a3 toward the twist target. Both are imposed as velocities at the new time level, with
//! a Baumgarte-type correction toward the clamp pose that keeps the closure error bounded
//! (docs/numerics.md §4; adaptive steps project instead, §11). Either end may instead be
//! pinned, free or sliding (docs/numerics.md §12.4): the s = 0 end's pose is then integrated
//! from its velocities, and the closure holds only what the moving end holds (§12.5).

use crate::analytic;
use crate::contact::crossings::{CrossingWatch, SelfCrossings};
use crate::geometry::{Centerline, exp_so3, log_so3};
use crate::observe::{self, Normalization, Observables, Quadrature};
use crate::rod::{DisturbanceKind, NodeState, RodState};
use crate::scenario::Scene;
use crate::scenario::travel::TravelLimits;
use crate::snapshot::{Pose, RodSnapshot, SweepDirection};
use crate::solver::closure::{ClosureProjection, closure_error};
use crate::solver::step_control::{StepController, Verdict};
use crate::solver::{ClampMotion, DtMode, EndCondition, FailureCause, RodSolver, SpaceOrder};
use nalgebra::{Matrix3, Vector3};
use rand::RngExt;
use rand_chacha::ChaCha8Rng;
use rand_core::SeedableRng;
use std::f64::consts::PI;

/// Surface gap, as a fraction of the contact diameter, below which a reconstructed shape
/// counts as passing through itself (–).
const INTERPENETRATION_TOLERANCE: f64 = 5e-3;

/// Live loading targets that the viewer (or a protocol) changes between steps.
#[derive(Clone, Debug, PartialEq)]
pub struct Loading {
    /// End shortening the moving clamp travels toward (normalized by L).
    pub d_target: f64,
    /// Clamp speed |ḋ| (m/s).
    pub rate_m_per_s: f64,
    /// Total end rotation the moving clamp turns toward (turns).
    pub twist_target_turns: f64,
    /// Clamp turning speed (turns/s).
    pub twist_rate_turns_per_s: f64,
    /// Further targets of d after the current one is reached (a sweep up and back).
    pub queue: Vec<f64>,
    /// Lowest d the clamp is driven to, whatever the target (normalized); defaults to
    /// [`MIN_D_TARGET`].
    pub d_min: f64,
}

/// What went wrong in a simulation.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The scene was refused.
    #[error("invalid scene: {0}")]
    Scene(String),
    /// The consistent start of the history failed (the initial state is kept).
    #[error("the initial state cannot be started: {0}")]
    Start(FailureCause),
    /// The solver could not advance; the last good state is kept.
    #[error(transparent)]
    Solver(#[from] StepFailure),
}

/// A step of [`Simulation::step`] that could not be taken. The simulation keeps the last
/// good state: the one at `kept_time_s`, the end of the last accepted (sub)step.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error(
    "step {step} from t = {start_time_s:.6} s failed{} (substep {substep_s:.3e} s): {cause}; \
     the last good state (t = {kept_time_s:.6} s) is kept{}{}",
    match halvings { Some(k) => format!(" after {k} halvings"), None => String::new() },
    match coupling_feed { Some(feed) => format!("; {feed}"), None => String::new() },
    match passed_through.as_ref().and_then(|p| p.warning()) { Some(w) => format!("; {w}"), None => String::new() }
)]
pub struct StepFailure {
    /// The number of the step that failed (1 for the first step).
    pub step: u64,
    /// Time at which the step started (s).
    pub start_time_s: f64,
    /// Time of the state that is kept (s): the step's start or the end of its last accepted
    /// substep.
    pub kept_time_s: f64,
    /// Length of the last substep tried (s).
    pub substep_s: f64,
    /// Halvings done before giving up (fixed steps); `None` for adaptive steps, which stop
    /// below `numerics.dt_min`.
    pub halvings: Option<u32>,
    /// Why the last attempt failed.
    pub cause: FailureCause,
    /// Set when the tension–torsion coupling fed the rod a large part of its energy shortly
    /// before the failure, or drew it out (the motion the step could not follow gained or lost
    /// energy through eq. 19 itself, docs/numerics.md §15).
    pub coupling_feed: Option<Box<CouplingFeed>>,
    /// Set when the rod, with self-contact off, had passed through itself before the
    /// failure ([`Simulation::self_crossings`]): the step started from a shape no real rod
    /// takes.
    pub passed_through: Option<Box<SelfCrossings>>,
}

/// Energy the tension–torsion coupling fed into the rod, or drew out of it, shortly before a
/// failed step ([`observe::coupling_work`]): the largest rise of its cumulative work over the
/// last [`COUPLING_WINDOW_STEPS`] steps up to the kept state or, where that is small, its
/// largest fall, against the rod's mechanical energy where that change began.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CouplingFeed {
    /// Change of the coupling's cumulative work (J): > 0 fed into the rod, < 0 drawn out.
    pub work_j: f64,
    /// The rod's mechanical energy (kinetic + strain, box quadrature) where the change began
    /// (J).
    pub energy_j: f64,
    /// Time from the start of the change to the kept state (s).
    pub over_s: f64,
}

impl std::fmt::Display for CouplingFeed {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let (verb, direction, effect) = if self.work_j >= 0.0 {
            ("fed", "into", "gained energy from it")
        } else {
            ("drew", "out of", "lost energy to it")
        };
        write!(
            f,
            "in the {} s before it, the tension–torsion coupling {verb} {:.3e} J {direction} the \
             rod, {} its energy then: on an inextensible rod eq. 19 does work of its own, and \
             this motion {effect} (docs/numerics.md §15)",
            seconds(self.over_s),
            self.work_j.abs(),
            share(self.work_j.abs() / self.energy_j)
        )
    }
}

impl std::error::Error for CouplingFeed {}

/// A duration (s) with two decimals, or in scientific notation below 0.01 s (the µs of a
/// DNA scene).
fn seconds(s: f64) -> String {
    if s >= 0.01 {
        format!("{s:.2}")
    } else {
        format!("{s:.2e}")
    }
}

/// A ratio as a percentage below 10, as a multiple above.
fn share(ratio: f64) -> String {
    if ratio < 10.0 {
        format!("{:.0} % of", 100.0 * ratio)
    } else {
        format!("{ratio:.2e} times")
    }
}

/// How many steps Δt back a failed step looks for the coupling's work (1 s at the Table-1
/// Δt; counted in steps so that the window fits every time scale, µs for DNA as s for
/// cables).
pub const COUPLING_WINDOW_STEPS: usize = 10;

/// A rise of the coupling's work above this fraction of the rod's energy is named in a
/// failure report (–): the coupling is then a leading term of the energy balance.
pub const COUPLING_FEED_FRACTION: f64 = 0.25;

/// What one call to [`Simulation::step`] did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// Time reached (s).
    pub t: f64,
    /// Newton iterations used (all substeps).
    pub newton_iters: u32,
    /// Number of substeps the step was split into (1 if not split).
    pub substeps: u32,
}

/// What a step changes besides the solver's level, saved at the start of a hybrid step whose
/// first attempt failed, to go back to when its halvings fail too (copied without
/// allocating).
struct StepStart {
    centerline: Centerline,
    tangents: Vec<Vector3<f64>>,
    tangent_derivs: Vec<Vector3<f64>>,
    d: f64,
    rotation_turns: f64,
    clamp_speed: f64,
    writhe: f64,
    direction: SweepDirection,
    d_target: f64,
    queue_len: usize,
    rng: ChaCha8Rng,
    thermal_rng: ChaCha8Rng,
    base: (Matrix3<f64>, Vector3<f64>),
    coupling_work_j: f64,
    crossings: SelfCrossings,
    /// The active contact pairs of the saved state (what a failed step gives back).
    contacts: Vec<crate::contact::ContactPair>,
}

/// A rod being simulated.
pub struct Simulation {
    scene: Scene,
    solver: RodSolver,
    centerline: Centerline,
    /// Reconstruction of a converged substep, checked before it is accepted.
    trial_centerline: Centerline,
    loading: Loading,
    norm: Normalization,
    /// Moving clamp: initial position and frame, and the axis it travels along.
    clamp_position0: Vector3<f64>,
    clamp_frame0: Matrix3<f64>,
    axis: Vector3<f64>,
    /// Current end shortening (normalized) and end rotation (turns) of the moving clamp.
    d: f64,
    d_initial: f64,
    rotation_turns: f64,
    rotation_initial: f64,
    /// Signed clamp speed along d (m/s), acceleration-limited.
    clamp_speed: f64,
    /// The moving clamp slides freely along its axis (zero axial force).
    axial_free: bool,
    direction: SweepDirection,
    writhe: f64,
    tangents: Vec<Vector3<f64>>,
    tangent_derivs: Vec<Vector3<f64>>,
    tangents_new: Vec<Vector3<f64>>,
    tangent_derivs_new: Vec<Vector3<f64>>,
    flow: Vec<Vector3<f64>>,
    /// The flow set for the step with a sheared current: `flow` plus G x at the nodes.
    flow_at_nodes: Vec<Vector3<f64>>,
    rng: ChaCha8Rng,
    /// The thermal forces' random stream (`thermal.seed`), drawn once per (sub)step in step
    /// order: independent of threads and timing (docs/numerics.md §14.4).
    thermal_rng: ChaCha8Rng,
    /// The rod has thermal forces or had them earlier in this run (set wherever they are
    /// turned on): its shape keeps the grid-scale kinks
    /// that only the projection onto the clamps closes, so its steps stay projected when
    /// the temperature goes to 0 (docs/numerics.md §14.4).
    kicked: bool,
    steps: u64,
    last_iters: u32,
    rest_velocity: f64,
    rest_angular_velocity: f64,
    /// Step-size controller of adaptive steps.
    controller: StepController,
    /// Work storage of the closure projection of adaptive steps.
    projection: ClosureProjection,
    /// Adaptive step attempts rejected so far.
    rejected_steps: u64,
    /// The bending time L²√(m/A) of the rod (s).
    bending_time_s: f64,
    /// Fixed steps taken over by adaptive substeps ([`DtMode::Hybrid`]).
    rescued_steps: u64,
    /// The run started from the equilibrium between the clamps (adaptive and hybrid runs).
    relaxed_start: bool,
    /// The start of the current hybrid step, once its first attempt has failed.
    step_start: StepStart,
    /// Adaptive substeps are being taken: no Baumgarte term (they project instead).
    adaptive_substeps: bool,
    /// The substep a hybrid step starts with (s): Δt, or after hard steps the last one that
    /// worked, doubled at each step that needs no halving.
    hybrid_substep: f64,
    /// The output interval (index of its start, t/Δt) whose disturbance adaptive substeps
    /// hold, and whether a flow was drawn for it.
    flow_interval: Option<i64>,
    flow_drawn: bool,
    /// Pose of the s = 0 end (`body_from_inertial` frame, position in m) that the rod is
    /// reconstructed from: the fixed clamp's (identity, origin) unless that end moves.
    base: (Matrix3<f64>, Vector3<f64>),
    /// The same after the substep being tried.
    trial_base: (Matrix3<f64>, Vector3<f64>),
    /// Work the tension–torsion coupling has done on the rod since the start (J), summed over
    /// accepted substeps ([`observe::coupling_work`]; 0 without coupling).
    coupling_work_j: f64,
    /// (t (s), coupling work (J), mechanical energy (J)) at the start and after each of the
    /// last [`COUPLING_WINDOW_STEPS`] steps (kept with coupling only, allocated once), for
    /// the failure report.
    coupling_history: std::collections::VecDeque<(f64, f64, f64)>,
    /// With self-contact off: the watch for substeps in which the rod passes through itself.
    crossing_watch: Option<CrossingWatch>,
    /// With self-contact on: the active pairs of the last accepted state (at the start of a
    /// step and after each accepted substep), given back to the contact set when a step
    /// fails, so that the observables after a failure are those of the state kept.
    accepted_contacts: Vec<crate::contact::ContactPair>,
}

/// Smallest end shortening the clamp is driven to (normalized). The straight rod, d → 0,
/// is a singular point of inextensible kinematics (docs/numerics.md §7): a sweep back, or
/// a target below this, stops here. At 0.002 (a bow of 2.8 % of L) the fast sweeps back
/// of twisted rods with tension–torsion coupling could not be stepped on once stopped
/// (§11.1, "The coupled stop"); at 0.005 (4.5 %) they run.
pub const MIN_D_TARGET: f64 = 5e-3;

/// Length of the backward-Euler step that relaxes the start of adaptive runs, in bending
/// times L²√(m/A) (–): inertia then weighs ~1e-6 of the elastic terms (a longer step leaves
/// Newton stalling at a scaled residual of ~1e-6 with tension–torsion coupling: the rate
/// unknowns ~ 1/h make the matrix ill-conditioned).
const RELAXATION_SPAN_BENDING_TIMES: f64 = 1e3;

/// The first adaptive step as a fraction of the output interval Δt (–): the controller
/// grows it within a few steps where the motion allows.
const FIRST_STEP_FRACTION: f64 = 0.1;
/// What is left of an output interval below this fraction of it is not stepped (–): the
/// substeps' times are sums of thousands of substeps, each rounded to the time's precision.
const SLIVER: f64 = 1e-9;

/// Closure error the projection of adaptive steps leaves at most (–).
pub const PROJECTION_TOL: f64 = 1e-12;

/// Time in which the moving clamp reaches its set speed from rest (s). A smooth start keeps
/// the lateral velocity that an inextensible, nearly straight rod needs bounded.
pub const CLAMP_RAMP_S: f64 = 1.0;

/// The thermal forces' generator for `seed`: ChaCha8 on a stream of its own, so that the
/// same seed as the disturbance's gives independent numbers.
fn thermal_stream(seed: u64) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(1);
    rng
}

fn move_toward(x: f64, target: f64, max_step: f64) -> f64 {
    if (target - x).abs() <= max_step {
        target
    } else {
        x + max_step * (target - x).signum()
    }
}

/// The initial curvature: R turns of uniform twist plus a minute in-plane imperfection
/// w(s) = ε(1 − cos 2πs/L)/2 in the inertial x–z plane, expressed in the twisting body
/// frame (docs/numerics.md: the straight rod is a singular point of the kinematics).
fn initial_state(scene: &Scene) -> RodState {
    let rod = &scene.rod;
    let l = rod.length_m;
    let twist = 2.0 * PI * scene.loading.twist_turns / l;
    let eps = scene.numerics.imperfection_m;
    let mut state = RodState::straight(rod.intervals, twist);
    let (fixed, moving) = (
        scene.ends.fixed.holds_frame(),
        scene.ends.moving.holds_frame(),
    );
    for (i, node) in state.nodes.iter_mut().enumerate() {
        let s = rod.s_node(i);
        // A shape whose curvature vanishes at every end that carries no moment
        // (docs/numerics.md §12.4); between two held frames the first clamped mode's
        // cosine of §7.
        let bend = match (fixed, moving) {
            (true, true) => 0.5 * eps * (2.0 * PI / l).powi(2) * (2.0 * PI * s / l).cos(),
            (true, false) => eps * (0.5 * PI / l).powi(2) * (0.5 * PI * s / l).cos(),
            (false, true) => eps * (0.5 * PI / l).powi(2) * (0.5 * PI * s / l).sin(),
            (false, false) => eps * (PI / l).powi(2) * (PI * s / l).sin(),
        };
        // The moving clamp's offset δ across the axis: the S-bend of curvature
        // (2π|δ|/L²) sin(2πs/L) toward δ leaves the end tangent along the axis and moves the
        // end by δ (to O(|δ|³/L²)) and by 0.75|δ|²/L along it.
        let offset = scene.loading.clamp_offset();
        let s_bend = 2.0 * PI / (l * l) * (2.0 * PI * s / l).sin();
        let frame = exp_so3(&Vector3::new(0.0, 0.0, -twist * s));
        node.k += frame
            * (Vector3::new(0.0, bend, 0.0) + s_bend * Vector3::new(-offset.y, offset.x, 0.0));
    }
    state
}

impl Simulation {
    /// Builds the initial state of `scene` (straight rod with R turns, at rest); with
    /// adaptive steps the imperfect shape is first moved to the equilibrium between its
    /// clamps (docs/numerics.md §11).
    pub fn new(scene: &Scene) -> Result<Self, SimError> {
        scene
            .rod
            .validate()
            .map_err(|e| SimError::Scene(e.to_string()))?;
        let mut sim = Self::from_state(scene, initial_state(scene))?;
        match scene.numerics.dt_mode {
            DtMode::Adaptive => {
                sim.relax_start()?;
                sim.fill_tangents(false);
                sim.relaxed_start = true;
            }
            DtMode::Hybrid => {
                // The imperfect shape at rest is far from equilibrium when the straight rod
                // is beyond its Greenhill twist (|R| ≳ 2 for the Table-1 rod): its tension
                // must jump to the buckling value at once, and the inextensible rod rattles
                // with tension spikes. Hybrid runs start from the equilibrium between the
                // clamps instead (docs/numerics.md §11.1); where that relaxation does not
                // converge they start as fixed steps do, from the imperfect shape.
                if sim.relax_start().is_ok() {
                    sim.fill_tangents(false);
                    sim.relaxed_start = true;
                } else {
                    sim = Self::from_state(scene, initial_state(scene))?;
                }
            }
            DtMode::Fixed => {}
        }
        Ok(sim)
    }

    /// Builds `scene` with the rod at rest in the shape of the nodal curvature `kappa`
    /// (body components, 1/m, one per node from the fixed clamp) instead of the scene's
    /// imperfection; the moving clamp starts at the reconstructed far end. For a release out
    /// of equilibrium to have a smooth solution the shape must be compatible with the
    /// clamps (e.g. a clamped–clamped beam mode, whose initial acceleration vanishes at the
    /// ends where the clamps hold the velocity at zero).
    pub fn with_initial_curvature(scene: &Scene, kappa: &[Vector3<f64>]) -> Result<Self, SimError> {
        scene
            .rod
            .validate()
            .map_err(|e| SimError::Scene(e.to_string()))?;
        if kappa.len() != scene.rod.intervals + 1 {
            return Err(SimError::Scene(format!(
                "{} initial curvatures for {} nodes",
                kappa.len(),
                scene.rod.intervals + 1
            )));
        }
        let mut state = RodState::straight(scene.rod.intervals, 0.0);
        for (node, k) in state.nodes.iter_mut().zip(kappa) {
            node.k = *k;
        }
        Self::from_state(scene, state)
    }

    fn from_state(scene: &Scene, state: RodState) -> Result<Self, SimError> {
        if !state.is_finite() {
            return Err(SimError::Scene("the initial state is not finite".into()));
        }
        let rod = &scene.rod;
        let nodes = rod.intervals + 1;
        let fourth = scene.numerics.space_order == SpaceOrder::Fourth;
        let mut centerline = Centerline::with_nodes(nodes).with_fourth_order(fourth);
        centerline.reconstruct(
            state.nodes.iter().map(|n| n.k),
            rod.ds(),
            &Matrix3::identity(),
            &Vector3::zeros(),
        );
        let axis = Vector3::z();
        let clamp_position0 = centerline.positions[nodes - 1];
        let clamp_frame0 = centerline.frames[nodes - 1];
        let d_initial = 1.0 - clamp_position0.dot(&axis) / rod.length_m;
        let fluid = scene.fluid.clone();
        let mut solver = RodSolver::new(rod, fluid, &scene.numerics, state);
        solver.set_ends(scene.ends);
        solver.set_gravity(&scene.gravity, rod.diameter_m);
        solver.set_frames(&centerline);
        solver.set_contact(scene.contact.model(rod));
        solver.set_clamp_bodies(scene.contact.clamp_bodies(rod, &scene.ends));
        let tube = scene.contact.diameter_m.unwrap_or(rod.diameter_m);
        solver.set_floor(
            scene
                .floor
                .map(|f| f.model(rod, tube, &scene.gravity, scene.fluid.as_ref())),
        );
        solver.set_thermal(scene.thermal.energy_j());
        let spec = &scene.loading;
        let loading = Loading {
            d_target: spec.d_end.max(MIN_D_TARGET),
            rate_m_per_s: spec.rate_m_per_s,
            twist_target_turns: spec.twist_target_turns.unwrap_or(spec.twist_turns),
            twist_rate_turns_per_s: spec.twist_rate_turns_per_s,
            queue: if spec.return_sweep {
                vec![MIN_D_TARGET]
            } else {
                Vec::new()
            },
            d_min: MIN_D_TARGET,
        };
        let norm = Normalization {
            length_m: rod.length_m,
            bending_stiffness: rod.reference_bending_stiffness(),
        };
        let m = rod.mass_per_length.at(0.5 * rod.length_m);
        let bending_time = match (rod.inertia_model, &scene.fluid) {
            // Overdamped, the rod's time is the viscous ξ_n L⁴/A (docs/numerics.md §14.3).
            (crate::rod::InertiaModel::None, Some(fluid)) => {
                fluid.stokes_drag(rod.length_m, rod.diameter_m).normal * rod.length_m.powi(4)
                    / norm.bending_stiffness
            }
            _ => rod.length_m.powi(2) * (m / norm.bending_stiffness).sqrt(),
        };
        let kicked = solver.thermal();
        let mut sim = Simulation {
            scene: scene.clone(),
            solver,
            trial_centerline: centerline.clone(),
            centerline,
            loading,
            norm,
            clamp_position0,
            clamp_frame0,
            axis,
            d: d_initial,
            d_initial,
            rotation_turns: spec.twist_turns,
            rotation_initial: spec.twist_turns,
            clamp_speed: 0.0,
            axial_free: false,
            direction: SweepDirection::Up,
            writhe: 0.0,
            tangents: vec![Vector3::zeros(); nodes],
            tangent_derivs: vec![Vector3::zeros(); nodes],
            tangents_new: vec![Vector3::zeros(); nodes],
            tangent_derivs_new: vec![Vector3::zeros(); nodes],
            flow: vec![Vector3::zeros(); nodes],
            flow_at_nodes: vec![Vector3::zeros(); nodes],
            rng: ChaCha8Rng::seed_from_u64(scene.disturbance.seed),
            thermal_rng: thermal_stream(scene.thermal.seed),
            kicked,
            steps: 0,
            last_iters: 0,
            rest_velocity: 1e-5 * rod.length_m / bending_time,
            rest_angular_velocity: 1e-5 / bending_time,
            controller: StepController::new(
                &scene.numerics,
                FIRST_STEP_FRACTION * scene.numerics.dt_s,
            ),
            projection: ClosureProjection::new(nodes),
            rejected_steps: 0,
            bending_time_s: bending_time,
            rescued_steps: 0,
            relaxed_start: false,
            step_start: StepStart {
                centerline: Centerline::with_nodes(nodes).with_fourth_order(fourth),
                tangents: vec![Vector3::zeros(); nodes],
                tangent_derivs: vec![Vector3::zeros(); nodes],
                d: d_initial,
                rotation_turns: spec.twist_turns,
                clamp_speed: 0.0,
                writhe: 0.0,
                direction: SweepDirection::Up,
                d_target: spec.d_end,
                queue_len: 0,
                rng: ChaCha8Rng::seed_from_u64(scene.disturbance.seed),
                thermal_rng: thermal_stream(scene.thermal.seed),
                base: (Matrix3::identity(), Vector3::zeros()),
                coupling_work_j: 0.0,
                crossings: SelfCrossings::default(),
                contacts: Vec::new(),
            },
            base: (Matrix3::identity(), Vector3::zeros()),
            trial_base: (Matrix3::identity(), Vector3::zeros()),
            coupling_work_j: 0.0,
            coupling_history: std::collections::VecDeque::with_capacity(COUPLING_WINDOW_STEPS + 1),
            crossing_watch: (!scene.contact.self_contact)
                .then(|| CrossingWatch::new(scene.rod.intervals, scene.rod.ds())),
            accepted_contacts: Vec::new(),
            adaptive_substeps: false,
            hybrid_substep: scene.numerics.dt_s,
            flow_interval: None,
            flow_drawn: false,
        };
        sim.fill_tangents(false);
        sim.restart_coupling_window();
        // The zero history of a rod at rest is consistent: the imperfection is the first
        // Euler mode, an equilibrium once the solver finds its force (exactly for R = 0,
        // up to O(ε) for twisted rods).
        Ok(sim)
    }

    /// The start of adaptive runs: the initial shape is moved to the static equilibrium
    /// between the clamps where they are ([`RodSolver::relax_to_equilibrium`]) and its far
    /// end projected onto the moving clamp, so that error-controlled steps do not resolve
    /// the ringing of a shape that is not in equilibrium (docs/numerics.md §11).
    fn relax_start(&mut self) -> Result<(), SimError> {
        let span = RELAXATION_SPAN_BENDING_TIMES * self.bending_time_s;
        self.solver.set_frames(&self.centerline);
        self.solver
            .relax_to_equilibrium(span)
            .map_err(SimError::Start)?;
        if self.scene.ends.fixed != EndCondition::Clamp {
            // Backward Euler on the s = 0 end's pose, with the step's velocities.
            let (dx, turn) = self.solver.relaxed_end_motion();
            let frame = exp_so3(&(-turn)) * self.base.0;
            self.base = (frame, self.base.1 + frame.transpose() * dx);
        }
        self.trial_base = self.base;
        self.trial_centerline.reconstruct(
            self.solver.state().nodes.iter().map(|n| n.k),
            self.solver.ds(),
            &self.base.0,
            &self.base.1,
        );
        self.project_closure(self.d, self.rotation_turns)
            .map_err(|closure| SimError::Start(FailureCause::ProjectionFailed { closure }))?;
        std::mem::swap(&mut self.centerline, &mut self.trial_centerline);
        Ok(())
    }

    /// Moves the rod to its static equilibrium under its loads with the ends held where they
    /// are: rounds of [`RodSolver::relax_to_equilibrium`] (one backward-Euler step of 1e3
    /// bending times each) until a round changes the curvature by less than `tol` (max-norm
    /// of Δκ·L, –), at most `rounds` rounds. Each round turns the weight with the frames the
    /// last one reached, so the fixed point is the discrete static equilibrium of the box
    /// rows (docs/numerics.md §12.3). Returns the rounds taken; the rod is then at rest at
    /// t = 0. Not for a rod free at both ends (it has no equilibrium under gravity).
    pub fn relax_to_rest(&mut self, rounds: u32, tol: f64) -> Result<u32, SimError> {
        let l = self.scene.rod.length_m;
        let mut before: Vec<Vector3<f64>> = self.solver.state().nodes.iter().map(|n| n.k).collect();
        for round in 1..=rounds {
            self.relax_start()?;
            self.fill_tangents(false);
            let mut change = 0.0f64;
            for (b, n) in before.iter_mut().zip(&self.solver.state().nodes) {
                change = change.max((n.k - *b).amax() * l);
                *b = n.k;
            }
            if self.scene.ends.moving == EndCondition::Free {
                self.d = self.measured_shortening();
            }
            if change < tol {
                return Ok(round);
            }
        }
        Err(SimError::Start(FailureCause::NotConverged {
            iterations: rounds,
            residual: f64::NAN,
        }))
    }

    fn fill_tangents(&mut self, new: bool) {
        let (t, dt) = if new {
            (&mut self.tangents_new, &mut self.tangent_derivs_new)
        } else {
            (&mut self.tangents, &mut self.tangent_derivs)
        };
        for i in 0..t.len() {
            t[i] = self.centerline.tangent(i);
            dt[i] = observe::tangent_derivative(&self.centerline, self.solver.state(), i);
        }
    }

    /// Pose of the moving clamp for end shortening `d` and rotation `turns`.
    fn clamp_pose(&self, d: f64, turns: f64) -> (Vector3<f64>, Matrix3<f64>) {
        let l = self.scene.rod.length_m;
        let position = self.clamp_position0 - self.axis * ((d - self.d_initial) * l);
        let spin = exp_so3(&Vector3::new(
            0.0,
            0.0,
            -2.0 * PI * (turns - self.rotation_initial),
        ));
        (position, spin * self.clamp_frame0)
    }

    /// End shortening and clamp speed after a step `h`: the clamp accelerates toward the set
    /// rate in [`CLAMP_RAMP_S`], brakes to stop at the target, never overshoots it.
    fn plan_travel(&self, h: f64) -> (f64, f64) {
        let l = self.scene.rod.length_m;
        let rate = self.loading.rate_m_per_s;
        let accel = rate / CLAMP_RAMP_S;
        let target = self.effective_target();
        let gap = (target - self.d) * l;
        if gap == 0.0 && self.clamp_speed == 0.0 {
            return (self.d, 0.0);
        }
        let (desired, max_change) = if self.scene.numerics.dt_mode == DtMode::Fixed {
            // The paper-reproduction protocol: constant acceleration from rest, and braking
            // at the constant deceleration √(2·accel·gap) judged at the step's start (which
            // lags by a step and can arrive with speed left).
            let braking = (2.0 * accel * gap.abs()).sqrt();
            (gap.signum() * rate.min(braking), accel * h)
        } else {
            // The first CLAMP_RAMP_S of travel: a smooth start, the speed rate·(3x² − 2x³)
            // of x = elapsed/CLAMP_RAMP_S, whose acceleration starts at zero and peaks at
            // 1.5 rate/CLAMP_RAMP_S (docs/numerics.md §11.1). Braking: the speed at the
            // step's end from which the clamp still stops in what the step leaves of the gap,
            // its deceleration falling to zero at the target (scenario::travel, §9).
            let moving_for = self.solver.time() + h - self.scene.loading.hold_s;
            let (cap, speed_up) = if moving_for < CLAMP_RAMP_S {
                let x = (moving_for / CLAMP_RAMP_S).clamp(0.0, 1.0);
                (rate * x * x * (3.0 - 2.0 * x), 1.5 * accel * h)
            } else {
                (rate, accel * h)
            };
            let limits = TravelLimits::for_rate(rate, CLAMP_RAMP_S);
            let toward = gap.signum() * self.clamp_speed;
            let braking = limits.braking_speed(gap.abs(), toward, h);
            let desired = gap.signum() * rate.min(braking).min(cap);
            let slowing =
                desired.abs() < self.clamp_speed.abs() || desired * self.clamp_speed < 0.0;
            let max_change = if slowing {
                limits.peak_deceleration() * h
            } else {
                speed_up
            };
            (desired, max_change)
        };
        let speed1 = move_toward(self.clamp_speed, desired, max_change);
        let travel = 0.5 * (self.clamp_speed + speed1) * h;
        if travel.abs() >= gap.abs() || (gap.abs() < 1e-12 * l && speed1.abs() < accel * h) {
            (target, 0.0)
        } else {
            (self.d + travel / l, speed1)
        }
    }

    /// Whether accepted steps are projected onto the clamps (adaptive and hybrid steps,
    /// thermal runs), so that no Baumgarte correction is imposed in the step.
    fn projects_every_step(&self) -> bool {
        self.adaptive_substeps || self.kicked || self.scene.numerics.dt_mode == DtMode::Hybrid
    }

    /// The clamp targets reached after a step `h` from now, and the clamp motion to impose.
    fn plan_clamp(&self, h: f64) -> (f64, f64, f64, ClampMotion) {
        let l = self.scene.rod.length_m;
        let holding = self.solver.time() < self.scene.loading.hold_s;
        let (d1, speed1, r1) = if holding {
            (self.d, 0.0, self.rotation_turns)
        } else {
            let (d1, speed1) = self.plan_travel(h);
            (
                d1,
                speed1,
                move_toward(
                    self.rotation_turns,
                    self.loading.twist_target_turns,
                    self.loading.twist_rate_turns_per_s * h,
                ),
            )
        };
        let (_, frame1) = self.clamp_pose(d1, r1);
        let velocity_inertial = -self.axis * ((d1 - self.d) * l / h);
        let mut velocity = frame1 * velocity_inertial;
        let mut angular_velocity =
            Vector3::new(0.0, 0.0, 2.0 * PI * (r1 - self.rotation_turns) / h);
        // Closure correction toward the clamp pose at the current level (fixed steps).
        // Adaptive, hybrid and thermal steps project the far end onto the clamp instead.
        let gain = if self.projects_every_step() {
            0.0
        } else {
            self.scene.numerics.closure_gain
        };
        let moving = self.scene.ends.moving;
        if gain > 0.0 && moving.holds_position() {
            let last = self.centerline.positions.len() - 1;
            let (p_c, frame_c) = self.clamp_pose(self.d, self.rotation_turns);
            let end_frame = self.centerline.frames[last];
            let e_p = p_c - self.centerline.positions[last];
            velocity += end_frame * e_p * (gain / h);
            if moving.holds_frame() {
                let e_r = -log_so3(&(frame_c * end_frame.transpose()));
                angular_velocity += e_r * (gain / h);
            }
        }
        if moving == EndCondition::Free {
            // Nothing is imposed at a free end; no clamp travels.
            return (
                self.d,
                0.0,
                self.rotation_turns,
                ClampMotion {
                    axial_free: self.axial_free,
                    ..ClampMotion::default()
                },
            );
        }
        (
            d1,
            speed1,
            r1,
            ClampMotion {
                velocity,
                angular_velocity,
                axial_free: self.axial_free,
            },
        )
    }

    /// Draws a new far-field flow (the current plus the random disturbance) and sets it for
    /// a step `h` (s).
    fn draw_flow(&mut self, h: f64) {
        if self.draw_disturbance() {
            self.apply_flow(h);
        }
    }

    /// Draws the far-field flow of the next step(s) into `self.flow` (inertial, m/s): the
    /// fluid's current plus the random disturbance. Returns false (and clears the solver's
    /// flow) when there is no flow at all.
    fn draw_disturbance(&mut self) -> bool {
        if self.solver.fluid().is_none() {
            return false;
        }
        let current = self.solver.fluid().map(|f| f.current).unwrap_or_default();
        let sheared = self
            .solver
            .fluid()
            .is_some_and(|f| f.current_gradient != Matrix3::zeros());
        let kind = self.scene.disturbance.kind;
        let amp = self.scene.disturbance.amplitude;
        if kind == DisturbanceKind::None && current == Vector3::zeros() && !sheared {
            self.solver.clear_flow();
            return false;
        }
        for u in self.flow.iter_mut() {
            *u = current;
            match kind {
                DisturbanceKind::None => {}
                DisturbanceKind::Planar => {
                    u.x += amp * (self.rng.random::<f64>() - 0.5);
                    u.z += amp * (self.rng.random::<f64>() - 0.5);
                }
                DisturbanceKind::Spatial => {
                    u.x += amp * (self.rng.random::<f64>() - 0.5);
                    u.y += amp * (self.rng.random::<f64>() - 0.5);
                    u.z += amp * (self.rng.random::<f64>() - 0.5);
                }
            }
        }
        true
    }

    /// Sets the flow drawn last for a step `h` (s), in the body frames of the current state,
    /// with a sheared current's part G x at the nodes' positions at the start of the step
    /// (docs/numerics.md §12.1).
    fn apply_flow(&mut self, h: f64) {
        let Some(gradient) = self.solver.fluid().map(|f| f.current_gradient) else {
            return;
        };
        if gradient == Matrix3::zeros() {
            self.solver.set_flow(&self.centerline, &self.flow, h);
            return;
        }
        for ((u, drawn), x) in self
            .flow_at_nodes
            .iter_mut()
            .zip(&self.flow)
            .zip(&self.centerline.positions)
        {
            *u = drawn + gradient * x;
        }
        self.solver
            .set_flow(&self.centerline, &self.flow_at_nodes, h);
    }

    /// Advances one time step Δt with the current loading targets.
    ///
    /// With adaptive steps ([`crate::solver::DtMode::Adaptive`]) Δt is the output interval:
    /// the state is advanced to the next multiple of Δt by as many error-controlled steps
    /// as the motion needs, the last one cut to land on it (docs/numerics.md §11). With fixed
    /// steps a step whose Newton iteration fails is retried as substeps of half the length,
    /// down to Δt/2^max_halvings. If a step cannot be taken, the error says which step and
    /// why ([`StepFailure`]), and the last good state (the end of the last accepted
    /// substep) is kept.
    pub fn step(&mut self) -> Result<StepReport, SimError> {
        self.keep_accepted_contacts();
        let result = if self.scene.numerics.is_adaptive() {
            let target = (self.steps + 1) as f64 * self.scene.numerics.dt_s;
            self.advance_adaptive(target).inspect(|_| self.steps += 1)
        } else {
            self.step_fixed()
        };
        if result.is_err() && self.solver.contact().is_some() {
            // The kept state's candidates, as a step of Δt from it finds them: the smallest
            // gap the snapshot reports is theirs, not those of the last failed trial (whose
            // reach depends on its length).
            self.solver
                .begin_contact_step(&self.centerline, self.scene.numerics.dt_s);
            self.solver.restore_contacts(&self.accepted_contacts);
        }
        let result = self.watch_coupling(result);
        self.name_crossings(result)
    }

    /// Copies the contact set's active pairs as those of the accepted state.
    fn keep_accepted_contacts(&mut self) {
        if let Some(c) = self.solver.contact() {
            self.accepted_contacts.clear();
            self.accepted_contacts.extend_from_slice(c.set().active());
        }
    }

    /// Names in a failure that the rod had passed through itself before it (self-contact
    /// off; [`StepFailure::passed_through`]).
    fn name_crossings(&self, result: Result<StepReport, SimError>) -> Result<StepReport, SimError> {
        match result {
            Err(SimError::Solver(mut failure)) => {
                let crossings = self.self_crossings();
                if crossings.count > 0 {
                    failure.passed_through = Some(Box::new(crossings));
                }
                Err(SimError::Solver(failure))
            }
            other => other,
        }
    }

    /// Keeps the coupling's work over the last [`COUPLING_WINDOW_STEPS`] steps (with coupling
    /// only) and names it in a failure it fed ([`CouplingFeed`]).
    fn watch_coupling(
        &mut self,
        result: Result<StepReport, SimError>,
    ) -> Result<StepReport, SimError> {
        if self.solver.constitutive().c5 == 0.0 {
            return result;
        }
        let t = self.solver.time();
        // Every entry is at or before `t`: pushed after completed steps, and a failed step
        // keeps its start or later.
        match result {
            Ok(report) => {
                let energy = self.mechanical_energy();
                if self.coupling_history.len() > COUPLING_WINDOW_STEPS {
                    self.coupling_history.pop_front();
                }
                self.coupling_history
                    .push_back((t, self.coupling_work_j, energy));
                Ok(report)
            }
            Err(SimError::Solver(mut failure)) => {
                let now = self.coupling_work_j;
                let history = &self.coupling_history;
                // The largest rise up to the kept state, else the largest fall: a motion
                // that gained energy from the coupling, or lost it to it.
                let least = history.iter().min_by(|a, b| a.1.total_cmp(&b.1));
                let most = history.iter().max_by(|a, b| a.1.total_cmp(&b.1));
                let leading = |&(t0, w0, e0): &(f64, f64, f64)| {
                    let work = now - w0;
                    (work.abs() > COUPLING_FEED_FRACTION * e0).then_some(CouplingFeed {
                        work_j: work,
                        energy_j: e0,
                        over_s: t - t0,
                    })
                };
                // The kept state can lie below every entry of the window (a failed step's
                // substeps drew the energy out), so a "rise" from the least can be negative:
                // only a true rise counts, and a fall is measured from the most.
                let feed = least
                    .and_then(leading)
                    .filter(|f| f.work_j > 0.0)
                    .or_else(|| most.and_then(leading).filter(|f| f.work_j < 0.0));
                failure.coupling_feed = feed.map(Box::new);
                Err(SimError::Solver(failure))
            }
            Err(e) => Err(e),
        }
    }

    /// Mechanical energy of the rod, kinetic + strain (J), in the box quadrature
    /// ([`observe::box_energy`], the torsion term ½q3²/C with the coupling of eq. 19).
    pub fn mechanical_energy(&self) -> f64 {
        observe::box_energy(
            self.solver.state(),
            self.solver.constitutive(),
            self.solver.ds(),
        )
    }

    /// The accepted substeps in which the rod, with self-contact off, passed through itself
    /// (its centerline through itself) and where the first of them ended
    /// ([`crate::contact::crossings`]); none with self-contact on, which prevents it.
    pub fn self_crossings(&self) -> SelfCrossings {
        self.crossing_watch
            .as_ref()
            .map(CrossingWatch::found)
            .unwrap_or_default()
    }

    /// Work the tension–torsion coupling has done on the rod since the start (J): what eq.
    /// 19 on an inextensible rod puts into it by itself ([`observe::coupling_work`],
    /// docs/numerics.md §15); 0 without coupling.
    pub fn coupling_work(&self) -> f64 {
        self.coupling_work_j
    }

    /// Advances `intervals` output intervals Δt at once. With adaptive steps the state goes
    /// to the end time in one run of steps, landing on none of the times in between (the
    /// steps may then be longer than Δt, up to `numerics.dt_max`). Otherwise it is
    /// `intervals` calls of [`Simulation::step`], stopping after the one in which the
    /// loading protocol ends. Returns the report of the whole advance.
    pub fn step_intervals(&mut self, intervals: u64) -> Result<StepReport, SimError> {
        if self.scene.numerics.is_adaptive() {
            let target = (self.steps + intervals) as f64 * self.scene.numerics.dt_s;
            let result = self
                .advance_adaptive(target)
                .inspect(|_| self.steps += intervals);
            let result = self.watch_coupling(result);
            return self.name_crossings(result);
        }
        let mut total = StepReport {
            t: self.solver.time(),
            newton_iters: 0,
            substeps: 0,
        };
        for _ in 0..intervals {
            let report = self.step()?;
            total.t = report.t;
            total.newton_iters += report.newton_iters;
            total.substeps += report.substeps;
            if self.protocol_done() {
                break;
            }
        }
        Ok(total)
    }

    /// The step of [`crate::solver::DtMode::Fixed`]: Δt, halved on failure.
    fn step_fixed(&mut self) -> Result<StepReport, SimError> {
        let start_time = self.solver.time();
        let dt = self.scene.numerics.dt_s;
        let hybrid = self.scene.numerics.dt_mode == DtMode::Hybrid;
        let max_halvings = self.scene.numerics.max_halvings;
        // Steps of a rod that has had thermal forces (now or earlier in the run).
        let thermal = self.kicked;
        let mut remaining = dt;
        // Hybrid steps start from the substep the last step could take (doubled), so that a
        // run of hard steps does not fail its way down the halvings every time.
        let mut h = if hybrid {
            self.hybrid_substep.min(dt)
        } else {
            dt
        };
        let mut halvings = 0;
        let mut failed = false;
        let mut iters = 0;
        let mut substeps = 0;
        // Set once error-controlled substeps have taken over part of the step (hybrid steps
        // only): whether the run's start was relaxed to its equilibrium for them.
        let mut rescue: Option<bool> = None;
        while remaining > SLIVER * dt {
            // From a rescue on, `numerics.max_substeps` bounds the substeps of the step, the
            // halved ones between its windows with the error-controlled ones.
            if rescue.is_some() && u64::from(substeps) >= self.scene.numerics.max_substeps {
                self.last_iters = iters;
                let substeps = u64::from(substeps);
                let cause = FailureCause::SubstepBudget { substeps };
                return Err(self.failure(self.steps + 1, start_time, h, None, cause));
            }
            h = h.min(remaining);
            let (d1, speed1, r1, motion) = self.plan_clamp(h);
            self.draw_flow(h);
            // Fresh thermal forces for every (sub)step, of variance ∝ 1/h.
            self.solver.draw_thermal(&mut self.thermal_rng, h);
            self.solver.save_level();
            self.solver.set_frames(&self.centerline);
            self.solver.begin_contact_step(&self.centerline, h);
            let outcome = self.solver.advance(h, &motion).and_then(|it| {
                self.advance_base(h);
                self.trial_centerline.reconstruct(
                    self.solver.state().nodes.iter().map(|n| n.k),
                    self.solver.ds(),
                    &self.trial_base.0,
                    &self.trial_base.1,
                );
                // Projected steps are checked for contact after the projection, which moves
                // the shape by up to numerics.max_closure.
                let projected = hybrid || thermal;
                if !projected && let Err(cause) = self.check_contact() {
                    self.solver.restore_level();
                    return Err(cause);
                }
                let before = self.closure_error();
                let after = self.closure_of(&self.trial_centerline, d1, r1);
                if !thermal && after > self.scene.numerics.max_closure && after > before {
                    self.solver.restore_level();
                    return Err(FailureCause::ClosureGrowth {
                        closure: after,
                        limit: self.scene.numerics.max_closure,
                    });
                }
                if hybrid || thermal {
                    // Hybrid and thermal steps are projected onto the clamps like adaptive
                    // ones: the closure is exact at every accepted step (§11.1). (With thermal
                    // forces the grid-scale kinks that the noise flips every step make the
                    // velocity-level closure drift by O(1) in a few steps, §14.4.)
                    return match self.project_closure(d1, r1) {
                        Ok(()) => match self.check_contact() {
                            Ok(()) => Ok(it),
                            Err(cause) => {
                                self.solver.restore_level();
                                Err(cause)
                            }
                        },
                        Err(closure) => {
                            self.solver.restore_level();
                            Err(FailureCause::ProjectionFailed { closure })
                        }
                    };
                }
                Ok(it)
            });
            match outcome {
                Ok(it) => {
                    iters += it;
                    substeps += 1;
                    remaining -= h;
                    self.clamp_speed = speed1;
                    std::mem::swap(&mut self.centerline, &mut self.trial_centerline);
                    self.after_substep(d1, r1);
                }
                Err(cause) => {
                    failed = true;
                    if hybrid && halvings == 0 {
                        // Nothing of the step is accepted yet: this is its start.
                        self.save_step_start();
                    }
                    if halvings >= max_halvings && hybrid {
                        // Error-controlled substeps take over for a window of the shortest
                        // halved length `h`, after which halved substeps of that length are
                        // tried again (a failure of one starts the next window there). The
                        // first window starts where the halvings began (the step's start, or
                        // after the substeps it took at the last step's substep length): the
                        // substeps of a hard start or snap are error-controlled from there.
                        if rescue.is_none() {
                            self.restore_step_start();
                            // The first step from the imperfect shape at rest: its force is
                            // not yet solved for, which error-controlled substeps cannot
                            // absorb (with tension–torsion coupling the twist would have to
                            // jump with it); they start from the equilibrium instead, if it
                            // is found.
                            let relaxed = self.steps == 0
                                && self.solver.time() == 0.0
                                && !self.relaxed_start
                                && match self.relax_start() {
                                    Ok(()) => {
                                        self.fill_tangents(false);
                                        true
                                    }
                                    Err(_) => {
                                        self.restore_step_start();
                                        false
                                    }
                                };
                            self.rescued_steps += 1;
                            rescue = Some(relaxed);
                            // Counted from here on, for the substep budget (the halved
                            // substeps since the halvings began are undone).
                            substeps = 0;
                        }
                        let end = start_time + dt;
                        let window_end = self.solver.time() + h;
                        // No window shorter than half of `h` is left at the end.
                        let target = if end - window_end < 0.5 * h {
                            end
                        } else {
                            window_end
                        };
                        self.controller.restart_from(h);
                        let spent = u64::from(substeps);
                        match self.advance_adaptive_from(target, start_time, self.steps + 1, spent)
                        {
                            Ok(report) => {
                                iters += report.newton_iters;
                                substeps += report.substeps;
                            }
                            Err(SimError::Solver(failure))
                                if rescue == Some(true) && failure.kept_time_s == start_time =>
                            {
                                // Nothing accepted: the last good state is the shape as it
                                // was, not its relaxation.
                                self.restore_step_start();
                                return Err(SimError::Solver(failure));
                            }
                            Err(e) => return Err(e),
                        }
                        remaining = end - self.solver.time();
                        continue;
                    }
                    if halvings >= max_halvings {
                        self.last_iters = iters;
                        let step = self.steps + 1;
                        return Err(self.failure(step, start_time, h, Some(halvings), cause));
                    }
                    halvings += 1;
                    h *= 0.5;
                }
            }
        }
        self.steps += 1;
        self.last_iters = iters;
        // A rescued step leaves the next one to start from the substep it began with.
        if hybrid && rescue.is_none() {
            self.hybrid_substep = if failed { h } else { (2.0 * h).min(dt) };
        }
        Ok(StepReport {
            t: self.solver.time(),
            newton_iters: iters,
            substeps,
        })
    }

    /// The report of step `step`, begun at `start_time` (s), failing at a substep of
    /// `substep_s` (s) after `halvings` for `cause`; the kept state is the solver's now.
    fn failure(
        &self,
        step: u64,
        start_time: f64,
        substep_s: f64,
        halvings: Option<u32>,
        cause: FailureCause,
    ) -> SimError {
        SimError::Solver(StepFailure {
            step,
            start_time_s: start_time,
            kept_time_s: self.solver.time(),
            substep_s,
            halvings,
            cause,
            coupling_feed: None,
            passed_through: None,
        })
    }

    /// Saves what a step changes (the solver's level, the reconstruction, the clamp and the
    /// writhe bookkeeping, the loading queue, the disturbance's generator), without
    /// allocating.
    fn save_step_start(&mut self) {
        self.solver.save_step_start();
        let crossings = self.self_crossings();
        let s = &mut self.step_start;
        s.centerline.frames.copy_from_slice(&self.centerline.frames);
        s.centerline
            .positions
            .copy_from_slice(&self.centerline.positions);
        s.tangents.copy_from_slice(&self.tangents);
        s.tangent_derivs.copy_from_slice(&self.tangent_derivs);
        s.d = self.d;
        s.rotation_turns = self.rotation_turns;
        s.clamp_speed = self.clamp_speed;
        s.writhe = self.writhe;
        s.direction = self.direction;
        s.d_target = self.loading.d_target;
        s.queue_len = self.loading.queue.len();
        s.rng = self.rng.clone();
        s.thermal_rng = self.thermal_rng.clone();
        s.base = self.base;
        s.coupling_work_j = self.coupling_work_j;
        s.crossings = crossings;
        s.contacts.clear();
        s.contacts.extend_from_slice(&self.accepted_contacts);
    }

    /// Returns to what [`Simulation::save_step_start`] saved. A target the step took from
    /// the loading queue goes back to its front.
    fn restore_step_start(&mut self) {
        self.solver.restore_step_start();
        let s = &self.step_start;
        self.centerline.frames.copy_from_slice(&s.centerline.frames);
        self.centerline
            .positions
            .copy_from_slice(&s.centerline.positions);
        self.tangents.copy_from_slice(&s.tangents);
        self.tangent_derivs.copy_from_slice(&s.tangent_derivs);
        self.d = s.d;
        self.rotation_turns = s.rotation_turns;
        self.clamp_speed = s.clamp_speed;
        self.writhe = s.writhe;
        self.direction = s.direction;
        while self.loading.queue.len() < s.queue_len {
            self.loading.queue.insert(0, self.loading.d_target);
            self.loading.d_target = s.d_target;
        }
        self.loading.d_target = s.d_target;
        self.rng = s.rng.clone();
        self.thermal_rng = s.thermal_rng.clone();
        self.base = s.base;
        self.coupling_work_j = s.coupling_work_j;
        if let Some(watch) = self.crossing_watch.as_mut() {
            watch.set_found(s.crossings);
        }
        // The pairs a failed step gives back to the contact set are the saved state's, not
        // those of substeps this undoes (the set itself is left to the step that goes on).
        self.accepted_contacts.clear();
        self.accepted_contacts.extend_from_slice(&s.contacts);
    }

    /// Advances to time `target_s` by error-controlled steps (docs/numerics.md §11): each
    /// converged step is judged by its local error estimate and its closure drift (the
    /// larger of the two against `numerics.error_tol`), rejected and retried shorter when
    /// too large, and on acceptance the far end is projected onto its clamp. Steps are cut
    /// to land on `target_s`; such a cut does not shrink the controller's proposal.
    fn advance_adaptive(&mut self, target_s: f64) -> Result<StepReport, SimError> {
        self.advance_adaptive_from(target_s, self.solver.time(), self.steps + 1, 0)
    }

    /// [`Simulation::advance_adaptive`] as part of step `step`, which started at
    /// `start_time` (s), for the failure report, and which has taken `spent` substeps before
    /// (they count against `numerics.max_substeps`).
    fn advance_adaptive_from(
        &mut self,
        target_s: f64,
        start_time: f64,
        step: u64,
        spent: u64,
    ) -> Result<StepReport, SimError> {
        self.solver.set_adaptive(true);
        self.adaptive_substeps = true;
        let result = self.adaptive_substeps(target_s, start_time, step, spent);
        self.adaptive_substeps = false;
        self.solver.set_adaptive(self.scene.numerics.is_adaptive());
        result
    }

    fn adaptive_substeps(
        &mut self,
        target_s: f64,
        start_time: f64,
        step: u64,
        spent: u64,
    ) -> Result<StepReport, SimError> {
        let mut iters = 0;
        let mut substeps = 0;
        let budget = self.scene.numerics.max_substeps.saturating_sub(spent);
        let mut last_cause = None;
        // What is left of the interval below SLIVER × Δt is the round-off of the substeps'
        // times, not a step to take (a substep of 2e-13 s makes Newton's matrix singular).
        while target_s - self.solver.time() > SLIVER * self.scene.numerics.dt_s {
            if substeps >= budget {
                self.last_iters = iters;
                let cause = FailureCause::SubstepBudget {
                    substeps: spent + substeps,
                };
                let proposal = self.controller.proposal();
                return Err(self.failure(step, start_time, proposal, None, cause));
            }
            let remaining = target_s - self.solver.time();
            // The disturbance is drawn once per output interval Δt and held over its
            // substeps: drawn per substep it would be white noise in the step sequence,
            // which error control would chase (and results would depend on the steps).
            let interval = (self.solver.time() / self.scene.numerics.dt_s + 1e-9).floor() as i64;
            if self.flow_interval != Some(interval) {
                self.flow_interval = Some(interval);
                self.flow_drawn = self.draw_disturbance();
            }
            let proposal = self.controller.proposal();
            let mut h = if proposal >= remaining {
                remaining
            } else if proposal > 0.5 * remaining {
                // Two similar steps instead of a long one and a sliver.
                0.5 * remaining
            } else {
                proposal
            };
            loop {
                let (d1, speed1, r1, motion) = self.plan_clamp(h);
                if self.flow_drawn {
                    self.apply_flow(h);
                }
                self.solver.save_level();
                self.solver.set_frames(&self.centerline);
                self.solver.begin_contact_step(&self.centerline, h);
                let verdict = match self.solver.advance(h, &motion) {
                    Ok(it) => {
                        iters += it;
                        self.advance_base(h);
                        self.trial_centerline.reconstruct(
                            self.solver.state().nodes.iter().map(|n| n.k),
                            self.solver.ds(),
                            &self.trial_base.0,
                            &self.trial_base.1,
                        );
                        // The closure error the step added (the start may carry one from
                        // fixed steps that a rescue takes over; the projection removes it).
                        let drift = (self.closure_across(&self.trial_centerline, d1, r1)
                            - self.closure_across(&self.centerline, self.d, self.rotation_turns))
                        .max(0.0);
                        let error = self.solver.local_error().max(drift);
                        match self.controller.judge(h, error) {
                            Verdict::Accept { .. } => match self.project_closure(d1, r1) {
                                Ok(()) => match self.check_contact() {
                                    Ok(()) => None,
                                    Err(cause) => {
                                        last_cause = Some(cause);
                                        Some(self.controller.failed(h))
                                    }
                                },
                                Err(closure) => {
                                    last_cause = Some(FailureCause::ProjectionFailed { closure });
                                    Some(self.controller.failed(h))
                                }
                            },
                            other => {
                                last_cause = Some(FailureCause::ErrorTooLarge {
                                    error,
                                    tol: self.scene.numerics.error_tol,
                                });
                                Some(other)
                            }
                        }
                    }
                    Err(cause) => {
                        last_cause = Some(cause);
                        Some(self.controller.failed(h))
                    }
                };
                match verdict {
                    None => {
                        substeps += 1;
                        self.clamp_speed = speed1;
                        std::mem::swap(&mut self.centerline, &mut self.trial_centerline);
                        self.after_substep(d1, r1);
                        break;
                    }
                    Some(Verdict::Retry { h: shorter }) => {
                        self.solver.restore_level();
                        self.rejected_steps += 1;
                        h = shorter.min(remaining);
                    }
                    Some(_) => {
                        self.solver.restore_level();
                        self.last_iters = iters;
                        let cause = last_cause.unwrap_or(FailureCause::NonFinite);
                        return Err(self.failure(step, start_time, h, None, cause));
                    }
                }
            }
        }
        self.last_iters = iters;
        Ok(StepReport {
            t: self.solver.time(),
            newton_iters: iters,
            substeps: u32::try_from(substeps).unwrap_or(u32::MAX),
        })
    }

    /// Refuses a trial shape that passes through itself: with self-contact on, a surface gap
    /// below −[`INTERPENETRATION_TOLERANCE`] × D between two candidate pieces of the
    /// reconstructed tube (the step's barrier acts on positions predicted from its
    /// velocities, which the reconstruction from the curvature follows to O(h²)), or a
    /// motion from the last shape to the trial that carries the tube through itself
    /// ([`crate::contact::sweep`]).
    fn check_contact(&mut self) -> Result<(), FailureCause> {
        for obstacle in [self.solver.floor(), self.solver.clamp_bodies()]
            .into_iter()
            .flatten()
        {
            let gap_m = obstacle.min_gap_at(&self.trial_centerline.positions);
            if gap_m < -INTERPENETRATION_TOLERANCE * obstacle.model.diameter_m {
                return Err(FailureCause::Interpenetration { gap_m });
            }
        }
        if let Some(bodies) = self.solver.clamp_bodies()
            && let Some(bodies) = bodies.clamp_bodies()
        {
            // Each node's straight path through the step, as the self-contact's sweep. A node
            // that started outside the bodies (at least r_b + D/2 − 0.005 D from an axis, the
            // check above) must move 0.495 D to come within r_b = D/2 of it: shorter paths
            // are not followed.
            let reach = 4.0 * self.scene.rod.length_m;
            let least = 0.49 * bodies.barrier.diameter_m;
            let paths = self
                .centerline
                .positions
                .iter()
                .zip(&self.trial_centerline.positions);
            for (node, (from, to)) in paths.enumerate() {
                if (to - from).norm() >= least && bodies.path_crosses(from, to, reach) {
                    return Err(FailureCause::ThroughClampBody { node });
                }
            }
        }
        let Some(gap_m) = self
            .solver
            .contact_min_gap(&self.trial_centerline.positions)
        else {
            return Ok(());
        };
        let Some(model) = self.solver.contact().map(|c| c.model) else {
            return Ok(());
        };
        if gap_m < -INTERPENETRATION_TOLERANCE * model.diameter_m {
            return Err(FailureCause::Interpenetration { gap_m });
        }
        match self
            .solver
            .contact_crossing(&self.centerline.positions, &self.trial_centerline.positions)
        {
            Some(c) => Err(FailureCause::PassThrough {
                a: c.a,
                b: c.b,
                fraction: c.fraction,
            }),
            None => Ok(()),
        }
    }

    /// Projects the far end of the trial reconstruction (and the solver's curvature) onto
    /// the clamp pose at end shortening `d` and rotation `turns`; `Err` with the closure
    /// error left if it cannot.
    fn project_closure(&mut self, d: f64, turns: f64) -> Result<(), f64> {
        let (fixed, moving) = (self.scene.ends.fixed, self.scene.ends.moving);
        if moving == EndCondition::Free {
            return Ok(());
        }
        let (position, frame) = self.clamp_pose(d, turns);
        let ds = self.solver.ds();
        let length = self.scene.rod.length_m;
        let free_axis = self.free_axis(&frame);
        let projection = &mut self.projection;
        let line = &mut self.trial_centerline;
        let base = self.trial_base;
        self.solver
            .correct_state(|nodes| {
                projection.project_from(
                    nodes,
                    line,
                    ds,
                    length,
                    &position,
                    &frame,
                    free_axis.as_ref(),
                    moving.holds_frame(),
                    [!fixed.holds_frame(), !moving.holds_frame()],
                    &base,
                    PROJECTION_TOL,
                )
            })
            .map(|_| ())
    }

    /// The pose of the s = 0 end after a step `h` just taken by the solver, into
    /// `trial_base`: unchanged for a fixed clamp; otherwise the trapezoidal rule on
    /// `∂R/∂t = Lᵀv` and a midpoint rotation by `h(ω⁰ + ω¹)/2` (eq. 11–12) from the
    /// velocities of node 0 at the two levels (docs/numerics.md §12.5).
    fn advance_base(&mut self, h: f64) {
        if self.scene.ends.fixed == EndCondition::Clamp {
            self.trial_base = self.base;
            return;
        }
        let new = self.solver.state().nodes[0];
        let old = self.solver.saved_node(0);
        let (frame0, position0) = self.base;
        let frame1 = exp_so3(&(-(old.w + new.w) * (0.5 * h))) * frame0;
        let position1 =
            position0 + (frame0.transpose() * old.v + frame1.transpose() * new.v) * (0.5 * h);
        self.trial_base = (frame1, position1);
    }

    /// End shortening of the rod's far end itself (–): 1 − (R_N − R_c0)·axis/L measured from
    /// the fixed clamp's position along the clamp axis (for a free moving end).
    fn measured_shortening(&self) -> f64 {
        let last = self.centerline.positions.len() - 1;
        1.0 - self.centerline.positions[last].dot(&self.axis) / self.scene.rod.length_m
    }

    /// The axis the moving clamp slides along when it is axially free (its a3, inertial).
    fn free_axis(&self, clamp_frame: &Matrix3<f64>) -> Option<Vector3<f64>> {
        (self.axial_free || self.scene.ends.moving == EndCondition::Sliding)
            .then(|| clamp_frame.row(2).transpose().normalize())
    }

    /// Closure error of `line` against the clamp at (`d`, `turns`), leaving out the slide
    /// along a free clamp's axis (what the adaptive steps control and project).
    fn closure_across(&self, line: &Centerline, d: f64, turns: f64) -> f64 {
        let (p, frame) = self.clamp_pose(d, turns);
        match self.scene.ends.moving {
            EndCondition::Free => return 0.0,
            EndCondition::Pinned => {
                let end = line.positions[line.positions.len() - 1];
                return (p - end).norm() / self.scene.rod.length_m;
            }
            EndCondition::Clamp | EndCondition::Sliding => {}
        }
        match self.free_axis(&frame) {
            Some(a) => {
                let end = line.positions[line.positions.len() - 1];
                let along = a * a.dot(&(p - end));
                closure_error(line, &(p - along), &frame, self.scene.rod.length_m)
            }
            None => closure_error(line, &p, &frame, self.scene.rod.length_m),
        }
    }

    fn after_substep(&mut self, d1: f64, r1: f64) {
        self.keep_accepted_contacts();
        self.base = self.trial_base;
        if self.solver.constitutive().c5 != 0.0 {
            self.coupling_work_j += observe::coupling_work(
                self.solver.saved_state(),
                self.solver.state(),
                self.solver.constitutive(),
                self.solver.ds(),
            );
        }
        // A free moving end has no clamp: d is where its end is.
        let d1 = if self.scene.ends.moving == EndCondition::Free {
            self.measured_shortening()
        } else {
            d1
        };
        let previous = self.d;
        self.d = d1;
        self.rotation_turns = r1;
        self.direction = if d1 > previous {
            SweepDirection::Up
        } else if d1 < previous {
            SweepDirection::Down
        } else {
            SweepDirection::Hold
        };
        if self.d == self.effective_target() && !self.loading.queue.is_empty() {
            self.loading.d_target = self.loading.queue.remove(0);
        }
        self.fill_tangents(true);
        self.writhe += observe::writhe_change(
            &self.tangents,
            &self.tangent_derivs,
            &self.tangents_new,
            &self.tangent_derivs_new,
            self.solver.ds(),
            self.quadrature(),
        );
        std::mem::swap(&mut self.tangents, &mut self.tangents_new);
        std::mem::swap(&mut self.tangent_derivs, &mut self.tangent_derivs_new);
        // The shape before the substep is the trial reconstruction's, swapped out.
        if let Some(watch) = self.crossing_watch.as_mut() {
            let t = self.solver.time();
            watch.watch(
                &self.trial_centerline.positions,
                &self.centerline.positions,
                t,
                self.d,
            );
        }
    }

    /// The end shortening the clamp actually travels to: the target, but not below
    /// `loading.d_min`.
    pub fn effective_target(&self) -> f64 {
        self.loading.d_target.max(self.loading.d_min)
    }

    /// Lets the moving clamp slide freely along its axis (zero end tension) instead of
    /// following the end-shortening protocol: the clamped–sliding beam of linear theory.
    /// The reported d and the closure error then refer to the held clamp position.
    /// Before the first step this also restarts the time history consistently with the
    /// released end.
    pub fn set_axial_free(&mut self, free: bool) -> Result<(), SimError> {
        self.axial_free = free;
        if self.steps == 0 {
            let clamp = ClampMotion {
                axial_free: free,
                ..ClampMotion::default()
            };
            self.solver
                .start_consistently(&clamp)
                .map_err(SimError::Start)?;
        }
        Ok(())
    }

    /// Holds the moving clamp where it is and lets it slide freely along its axis, before
    /// the first step: the rod is released into a free vibration of the clamped–sliding
    /// beam (whose bending modes are the clamped–clamped ones).
    pub fn release(&mut self) -> Result<(), SimError> {
        self.hold_clamp();
        self.set_axial_free(true)
    }

    /// `scene`'s rod at rest in the first clamped–clamped mode shape of midspan deflection
    /// `amplitude_m` (m, in the x–z plane), released ([`Simulation::release`]). Unlike the
    /// default imperfection, this shape fits the clamps (w'''' = 0 at the ends), so the
    /// motion is smooth from t = 0 (docs/numerics.md §7).
    pub fn released_in_first_mode(scene: &Scene, amplitude_m: f64) -> Result<Self, SimError> {
        let rod = &scene.rod;
        let kappa: Vec<Vector3<f64>> = (0..=rod.intervals)
            .map(|i| {
                let bend = amplitude_m
                    * analytic::clamped_beam_mode_curvature(rod.s_node(i), rod.length_m);
                Vector3::new(0.0, bend, 0.0)
            })
            .collect();
        let mut sim = Simulation::with_initial_curvature(scene, &kappa)?;
        let half = 0.5 * rod.ds();
        sim.solver.set_midpoint_curvature(|e| {
            let s = rod.s_node(e) + half;
            Vector3::new(
                0.0,
                amplitude_m * analytic::clamped_beam_mode_curvature(s, rod.length_m),
                0.0,
            )
        });
        sim.release()?;
        Ok(sim)
    }

    /// Holds the moving clamp where it is from now on (no sweep, no twist change).
    pub fn hold_clamp(&mut self) {
        self.loading.d_target = self.d;
        self.loading.d_min = self.d.min(self.loading.d_min);
        self.loading.queue.clear();
        self.loading.twist_target_turns = self.rotation_turns;
    }

    /// The live loading targets.
    pub fn loading(&self) -> &Loading {
        &self.loading
    }

    /// Changes the live loading targets (takes effect at the next step).
    pub fn loading_mut(&mut self) -> &mut Loading {
        &mut self.loading
    }

    /// Changes the tension–torsion coupling k_c (takes effect at the next step).
    pub fn set_coupling(&mut self, k_c: f64) {
        self.scene.rod.coupling = k_c;
        self.solver.set_coupling_c5(self.scene.rod.coupling_c5());
        // The failure report's window starts again from here, with the new law's energy.
        self.restart_coupling_window();
    }

    /// Starts the window of [`Simulation::watch_coupling`] at the current state (empty
    /// without coupling).
    fn restart_coupling_window(&mut self) {
        self.coupling_history.clear();
        if self.solver.constitutive().c5 != 0.0 {
            let energy = self.mechanical_energy();
            self.coupling_history
                .push_back((self.solver.time(), self.coupling_work_j, energy));
        }
    }

    /// Validates the scene as `change` would leave it, without changing it: the error names
    /// the key ([`SimError::Scene`]).
    fn check_live_change(&self, change: impl FnOnce(&mut Scene)) -> Result<(), SimError> {
        let mut scene = self.scene.clone();
        change(&mut scene);
        scene
            .validate()
            .map_err(|e| SimError::Scene(format!("{}: {}", e.key, e.reason)))
    }

    /// Changes gravity to `g` (m/s², inertial; zero: no weight), with the buoyancy of the
    /// scene's fluid (eq. 25); takes effect at the next step. The floor's barrier keeps the
    /// stiffness it was set up with.
    ///
    /// # Errors
    /// [`SimError::Scene`] naming `gravity.g` for a non-finite vector; nothing changes.
    pub fn set_gravity(&mut self, g: Vector3<f64>) -> Result<(), SimError> {
        self.check_live_change(|scene| scene.gravity = g)?;
        self.scene.gravity = g;
        self.solver.set_gravity(&g, self.scene.rod.diameter_m);
        Ok(())
    }

    /// Changes the temperature of the thermal forces to `temperature_k` (K; 0: off), their
    /// random stream going on; takes effect at the next step.
    ///
    /// # Errors
    /// [`SimError::Scene`] where the scene cannot have thermal forces (no Stokes drag, or
    /// steps other than fixed ones), naming the key; nothing changes.
    pub fn set_temperature(&mut self, temperature_k: f64) -> Result<(), SimError> {
        self.check_live_change(|scene| scene.thermal.temperature_k = temperature_k)?;
        self.scene.thermal.temperature_k = temperature_k;
        self.solver.set_thermal(self.scene.thermal.energy_j());
        self.kicked |= self.solver.thermal();
        Ok(())
    }

    /// The solver (state, constitutive law) for diagnostics and tests.
    pub fn solver(&self) -> &RodSolver {
        &self.solver
    }

    /// The rule the observables integrate along the rod with, matched to the space order.
    pub fn quadrature(&self) -> Quadrature {
        Quadrature::for_fourth_order(self.centerline.is_fourth_order())
    }

    /// Frames and positions of the current state.
    pub fn centerline(&self) -> &Centerline {
        &self.centerline
    }

    /// Current end shortening d (normalized by L).
    pub fn end_shortening(&self) -> f64 {
        self.d
    }

    /// Closure error: |R(L) − clamp position|/L plus the rotation angle between the
    /// reconstructed end frame and the clamp frame (rad).
    pub fn closure_error(&self) -> f64 {
        self.closure_of(&self.centerline, self.d, self.rotation_turns)
    }

    /// Closure error of `line` against the clamp at end shortening `d` and rotation `turns`.
    fn closure_of(&self, line: &Centerline, d: f64, turns: f64) -> f64 {
        let (p, frame) = self.clamp_pose(d, turns);
        match self.scene.ends.moving {
            EndCondition::Free => 0.0,
            EndCondition::Pinned => {
                let end = line.positions[line.positions.len() - 1];
                (p - end).norm() / self.scene.rod.length_m
            }
            EndCondition::Sliding => self.closure_across(line, d, turns),
            EndCondition::Clamp => closure_error(line, &p, &frame, self.scene.rod.length_m),
        }
    }

    /// Adaptive step attempts rejected so far (error too large, Newton or projection
    /// failed).
    pub fn rejected_steps(&self) -> u64 {
        self.rejected_steps
    }

    /// Fixed steps that failed and were taken over by adaptive substeps so far
    /// ([`DtMode::Hybrid`]).
    pub fn rescued_steps(&self) -> u64 {
        self.rescued_steps
    }

    /// Observables of the current state.
    pub fn observables(&self) -> Observables {
        let state = self.solver.state();
        let law = self.solver.constitutive();
        let ds = self.solver.ds();
        let (ub, ut) = observe::strain_energies(state, law, ds, self.quadrature());
        let n0 = &state.nodes[0];
        let q0 = law.moment(0, &n0.k, &n0.f);
        let (contacts, contact_force) = self.solver.contact().map_or((0, 0.0), |c| {
            let pairs = u32::try_from(c.set().active().len()).unwrap_or(u32::MAX);
            (pairs, c.set().total_force(&c.model))
        });
        let (floor_force, floor_friction) = self.solver.floor().map_or((0.0, 0.0), |f| f.totals());
        Observables {
            t: self.solver.time(),
            d: self.d,
            end_tension: self.norm.tension(n0.f.z),
            end_torque: self.norm.torque(q0.z),
            strain_energy: self.norm.energy(ub + ut),
            bending_energy: self.norm.energy(ub),
            torsion_energy: self.norm.energy(ut),
            loop_angle: if self.centerline.is_fourth_order() {
                observe::loop_angle_fourth_order(&self.centerline)
            } else {
                observe::loop_angle(&self.centerline)
            },
            twist: observe::twist(state, ds, self.quadrature()),
            writhe: self.writhe,
            closure_error: self.closure_error(),
            newton_iters: self.last_iters,
            contacts,
            contact_force,
            floor_force,
            floor_friction,
            coupling_work: self.norm.energy(self.coupling_work_j),
        }
    }

    /// A snapshot of the current state for rendering.
    pub fn snapshot(&self) -> RodSnapshot {
        let state = self.solver.state();
        let law = self.solver.constitutive();
        let to3 = |v: &Vector3<f64>| [v.x, v.y, v.z];
        let axes = |m: &Matrix3<f64>| {
            [
                to3(&m.row(0).transpose()),
                to3(&m.row(1).transpose()),
                to3(&m.row(2).transpose()),
            ]
        };
        let (mut p_c, frame_c) = self.clamp_pose(self.d, self.rotation_turns);
        if self.scene.ends.moving == EndCondition::Sliding
            && let Some(end) = self.centerline.positions.last()
        {
            // The clamp slides along its axis with the rod's end (a bead on a rail).
            p_c += self.axis * (end - p_c).dot(&self.axis);
        }
        RodSnapshot {
            observables: self.observables(),
            length_m: self.scene.rod.length_m,
            diameter_m: self.scene.rod.diameter_m,
            centerline: self.centerline.positions.iter().map(to3).collect(),
            frames: self.centerline.frames.iter().map(axes).collect(),
            curvature: state.nodes.iter().map(|n: &NodeState| to3(&n.k)).collect(),
            internal_force: state.nodes.iter().map(|n| to3(&n.f)).collect(),
            energy_density: state
                .nodes
                .iter()
                .enumerate()
                .map(|(i, n)| {
                    let (b, t) = law.energy_density(i, &n.k, &n.f);
                    b + t
                })
                .collect(),
            fixed_clamp: Pose {
                position: [0.0; 3],
                axes: axes(&Matrix3::identity()),
            },
            moving_clamp: Pose {
                position: to3(&p_c),
                axes: axes(&frame_c),
            },
            direction: self.direction,
            contact_min_gap_m: self.solver.contact_min_gap(&self.centerline.positions),
            contact_points: self.contact_points(),
            clamp_bodies_m: self
                .solver
                .clamp_body_geometry()
                .map(|b| [b.radius_m, b.standoff_m - b.radius_m]),
            self_crossings: self.self_crossings(),
        }
    }

    /// The midpoints of the closest points of the active contact pairs on the current
    /// centerline, inertial (m); empty with contact off.
    fn contact_points(&self) -> Vec<[f64; 3]> {
        let Some(contact) = self.solver.contact() else {
            return Vec::new();
        };
        let r = &self.centerline.positions;
        // A clamp body's segments (past the rod's nodes) are where the step put them.
        let on = |seg: usize, frac: f64| {
            let (p, q) = (contact.point(r, seg), contact.point(r, seg + 1));
            p + (q - p) * frac
        };
        contact
            .set()
            .active()
            .iter()
            .map(|pair| {
                let (p, q) = (on(pair.a, pair.s), on(pair.b, pair.t));
                let m = if pair.b + 1 < r.len() {
                    // Between the two touching surfaces of the tube.
                    (p + q) * 0.5
                } else {
                    // Between the tube's surface and the clamp body's (q on its axis).
                    let r_b = contact.clamp_bodies().map_or(0.0, |b| b.radius_m);
                    let apart = (p - q).norm();
                    q + (p - q) * (0.5 * (r_b + apart - 0.5 * contact.model.diameter_m) / apart)
                };
                [m.x, m.y, m.z]
            })
            .collect()
    }

    /// True when the clamps have reached their targets and the rod has come to rest.
    pub fn is_at_rest(&self) -> bool {
        self.protocol_done()
            && self
                .solver
                .state()
                .nodes
                .iter()
                .all(|n| n.v.norm() < self.rest_velocity && n.w.norm() < self.rest_angular_velocity)
    }

    /// The rod's motion as a rigid turn about the clamp axis (through the fixed end) and
    /// the rest ([`observe::AxialTurn`]).
    pub fn turn_about_clamp_axis(&self) -> observe::AxialTurn {
        observe::turn_about_axis(
            &self.centerline,
            self.solver.state(),
            &self.centerline.positions[0],
            &self.axis.normalize(),
        )
    }

    /// True when the clamps have reached their targets and the rod is at rest in a frame
    /// turning rigidly about the clamp axis: the held state of an isotropic clamped rod,
    /// whose turn about that axis is a neutral mode ([`observe::AxialTurn`]).
    pub fn is_at_rest_turning_about_clamp_axis(&self) -> bool {
        let turn = self.turn_about_clamp_axis();
        self.protocol_done()
            && turn.velocity_residual < self.rest_velocity
            && turn.angular_velocity_residual < self.rest_angular_velocity
    }

    /// True when the loading targets (and queue) are all reached, or, where the scene sets
    /// `loading.duration`, when that time is reached.
    pub fn protocol_done(&self) -> bool {
        if let Some(duration) = self.scene.loading.duration_s {
            // The run's length is set: a small allowance for the sum of the steps.
            return self.solver.time() >= duration - 1e-9 * self.scene.numerics.dt_s;
        }
        self.d == self.effective_target()
            && self.loading.queue.is_empty()
            && self.rotation_turns == self.loading.twist_target_turns
    }

    /// The scene this simulation was built from (with live coupling changes applied).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Time steps taken so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }
}
