//! The simulation worker: a thread that owns the rod model, takes [`Command`]s over a
//! channel and publishes immutable snapshots through a single-slot latest-value handoff.
//!
//! - The UI never waits on a step: [`SimHandle::send`] only queues a command, and
//!   [`SimHandle::take_latest`] takes whatever frame is newest (older ones are dropped).
//! - The worker never waits on a frame: it overwrites the slot and calls the wake-up
//!   callback (the viewer's repaint request / event-loop proxy), once per frame taken: wake-ups
//!   are coalesced until the UI takes the frame.
//! - When paused, or when the rod is at rest and no target changes, the worker blocks in
//!   `recv` (no busy loop); with a finite speed it paces itself with `recv_timeout`, so
//!   commands still take effect at once.
//! - A failed step is published as [`SimFrame::error`] with a snapshot of the last good state
//!   the model kept (the end of its last accepted substep, which may be past the last step); the
//!   worker pauses and keeps taking commands.
//! - Every command handled is counted and the count published with the next frame
//!   ([`SimFrame::commands_handled`]); [`SimHandle::commands_sent`] counts the other end. When
//!   the two agree the frame reflects every command sent, and the viewer shows the worker's
//!   state (targets, speed, paused) rather than what it asked for.
//! - Pacing holds simulated time to wall time × speed; a solver that falls behind by more than
//!   [`MAX_PACING_LAG`] is not allowed to catch up in a burst later (the anchor moves).
//!
//! The worker is generic over [`RodModel`] so that the command/snapshot layer can be tested
//! without the solver (and the viewer run on demo geometry); [`Simulation`] implements it.
//!
//! While recording ([`Command::Record`]) the history keeps the snapshots of the steps that the
//! sampling rule of [`crate::run`] picks ([`Every::includes`]), counting the steps since the
//! last reset.

use crate::model::{Environment, RodModel};
use crate::observe::Observables;
use crate::render::headless::{gravity_up, rotated};
use crate::run::Every;
use crate::scenario::Scene;
use crate::simulation::{Loading, Simulation};
use crate::snapshot::{RodSnapshot, SweepDirection};
use glam::Quat;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Builds a model from a scene (initial state and on every [`Command::Reset`]).
pub type ModelFactory<M> = Box<dyn Fn(&Scene) -> Result<M, String> + Send>;

/// A command from the UI to the worker.
#[derive(Clone, Debug, PartialEq)]
pub enum Command {
    /// Move the clamp toward end shortening d (normalized by L); clears a queued sweep.
    SetDTarget(f64),
    /// Turn the moving clamp toward this total end rotation (turns).
    SetTwistTarget(f64),
    /// Set the tension–torsion coupling k_c (–).
    SetCoupling(f64),
    /// Set the clamp speed |ḋ| (m/s).
    SetRate(f64),
    /// Set gravity and temperature (refused with the reason shown, the old ones kept, where
    /// the scene cannot take them).
    SetEnvironment(Environment),
    /// Sweep to `d_end`, then (if `return_sweep`) back to the floor `loading.d_min`.
    Sweep {
        /// Far end of the sweep (normalized by L).
        d_end: f64,
        /// Come back to the floor `loading.d_min` afterwards.
        return_sweep: bool,
    },
    /// Stop advancing time.
    Pause,
    /// Resume advancing time.
    Play,
    /// Advance exactly one step (while paused).
    Step,
    /// Target speed: simulated seconds per wall-clock second; `f64::INFINITY` (or ≤ 0) runs
    /// as fast as the solver can. NaN is ignored.
    SetSpeed(f64),
    /// Start over from this scene (a new model): playing, at the speed the worker was started
    /// with, the readouts (steps, ms/step, real-time factor) cleared.
    Reset(Box<Scene>),
    /// Keep the snapshots of the steps K, 2K, … since the last reset in the history (for
    /// recording a PNG sequence; the sampling rule of [`crate::run`]); `None` (or K = 0)
    /// stops.
    Record(Option<usize>),
    /// End the worker.
    Shutdown,
}

/// Timing and state of the worker at a frame.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SimStats {
    /// Steps taken since the last reset.
    pub steps: u64,
    /// Wall-clock time per step, exponentially averaged (ms).
    pub ms_per_step: f64,
    /// Simulated time per wall-clock time while running, pacing and UI included: Δt over the
    /// exponentially averaged wall time per step (–).
    pub real_time_factor: f64,
    /// Paused (by the user or by an error).
    pub paused: bool,
    /// The rod is at rest and the worker sleeps.
    pub at_rest: bool,
    /// Target speed: simulated seconds per wall-clock second; `f64::INFINITY` when running as
    /// fast as the solver can.
    pub speed: f64,
}

/// One published frame.
#[derive(Clone, Debug)]
pub struct SimFrame {
    /// The latest good snapshot.
    pub snapshot: Arc<RodSnapshot>,
    /// Worker state at this frame.
    pub stats: SimStats,
    /// The live targets at this frame.
    pub loading: Loading,
    /// The tension–torsion coupling k_c (–) in force.
    pub coupling: f64,
    /// Gravity and temperature in force.
    pub environment: Environment,
    /// The last solver (or reset) error, kept until the next successful step or reset.
    pub error: Option<String>,
    /// Commands the worker has handled since it started (every command counts, ignored
    /// ones too); equal to [`SimHandle::commands_sent`] once the frame reflects them all.
    pub commands_handled: u64,
}

/// One step's entry in the history (every step is recorded, even when frames are dropped).
#[derive(Clone, Debug)]
pub struct HistoryEntry {
    /// Observables after the step.
    pub observables: Observables,
    /// Sweep direction at the step.
    pub direction: SweepDirection,
    /// The snapshot, when recording and this step is a K-th one.
    pub snapshot: Option<Arc<RodSnapshot>>,
    /// True for the first entry after a reset (plots start a new trace).
    pub reset: bool,
}

#[derive(Default)]
struct Shared {
    latest: Mutex<Option<Arc<SimFrame>>>,
    history: Mutex<Vec<HistoryEntry>>,
    /// A wake-up was sent and the UI has not taken the frame yet: wake-ups are coalesced, so
    /// a fast solver does not flood the event loop.
    wake_pending: AtomicBool,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // A panic while holding the lock leaves plain data; keep using it.
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Error starting the worker.
#[derive(Debug, thiserror::Error)]
pub enum SimThreadError {
    /// The initial model could not be built.
    #[error("cannot start the simulation: {0}")]
    Model(String),
    /// The OS refused a thread.
    #[error("cannot start the simulation thread: {0}")]
    Spawn(#[from] std::io::Error),
}

/// The UI's end of the worker.
pub struct SimHandle {
    tx: Sender<Command>,
    shared: Arc<Shared>,
    join: Option<JoinHandle<()>>,
    sent: AtomicU64,
}

impl SimHandle {
    /// Starts the worker on [`Simulation`] for `scene`, playing as fast as it can. `wake` is
    /// called after every publication (e.g. `egui::Context::request_repaint`).
    ///
    /// # Errors
    /// The scene is refused, or no thread can be started.
    pub fn spawn_simulation(
        scene: Scene,
        wake: Box<dyn Fn() + Send>,
    ) -> Result<Self, SimThreadError> {
        Self::spawn_simulation_paced(scene, wake, f64::INFINITY)
    }

    /// [`Self::spawn_simulation`] at `speed` simulated seconds per wall second from the first
    /// step on (`f64::INFINITY`: as fast as possible); [`Command::Reset`] returns to it.
    ///
    /// # Errors
    /// The scene is refused, or no thread can be started.
    pub fn spawn_simulation_paced(
        scene: Scene,
        wake: Box<dyn Fn() + Send>,
        speed: f64,
    ) -> Result<Self, SimThreadError> {
        let factory: ModelFactory<Simulation> =
            Box::new(|s: &Scene| Simulation::new(s).map_err(|e| e.to_string()));
        Self::spawn_paced(scene, factory, wake, speed)
    }

    /// Starts the worker on the model `factory` builds from `scene`, playing as fast as it
    /// can.
    ///
    /// # Errors
    /// The factory fails, or no thread can be started.
    pub fn spawn<M: RodModel>(
        scene: Scene,
        factory: ModelFactory<M>,
        wake: Box<dyn Fn() + Send>,
    ) -> Result<Self, SimThreadError> {
        Self::spawn_paced(scene, factory, wake, f64::INFINITY)
    }

    /// [`Self::spawn`] at `speed` simulated seconds per wall second from the first step on
    /// (`f64::INFINITY` or ≤ 0: as fast as possible); [`Command::Reset`] returns to it.
    ///
    /// # Errors
    /// The factory fails, or no thread can be started.
    pub fn spawn_paced<M: RodModel>(
        scene: Scene,
        factory: ModelFactory<M>,
        wake: Box<dyn Fn() + Send>,
        speed: f64,
    ) -> Result<Self, SimThreadError> {
        let speed = effective_speed(speed);
        let model = factory(&scene).map_err(SimThreadError::Model)?;
        let (tx, rx) = mpsc::channel();
        let first = model.snapshot();
        let display = gravity_up(&first, scene.gravity.into());
        let last = Arc::new(turned_for_display(first, display));
        let shared = Arc::new(Shared::default());
        let mut worker = Worker {
            model,
            factory,
            rx,
            shared: shared.clone(),
            wake,
            stats: SimStats {
                speed,
                ..SimStats::default()
            },
            default_speed: speed,
            coupling: scene.rod.coupling,
            handled: 0,
            error: None,
            record_every: None,
            pending_reset: false,
            step_requested: false,
            run_started: None,
            last,
            last_step_end: None,
            wall_per_step_s: 0.0,
            display,
        };
        worker.restart();
        let join = std::thread::Builder::new()
            .name("simulation".into())
            .spawn(move || worker.run())?;
        Ok(SimHandle {
            tx,
            shared,
            join: Some(join),
            sent: AtomicU64::new(0),
        })
    }

    /// Queues a command (never blocks). Returns false when the worker has ended.
    pub fn send(&self, cmd: Command) -> bool {
        let ok = self.tx.send(cmd).is_ok();
        if ok {
            self.sent.fetch_add(1, Ordering::AcqRel);
        }
        ok
    }

    /// Commands queued by [`Self::send`] so far (compare with [`SimFrame::commands_handled`]).
    pub fn commands_sent(&self) -> u64 {
        self.sent.load(Ordering::Acquire)
    }

    /// Takes the newest frame published since the last call, if any.
    pub fn take_latest(&self) -> Option<Arc<SimFrame>> {
        self.shared.wake_pending.store(false, Ordering::Release);
        lock(&self.shared.latest).take()
    }

    /// Takes the history entries of all steps since the last call.
    pub fn drain_history(&self) -> Vec<HistoryEntry> {
        std::mem::take(&mut *lock(&self.shared.history))
    }

    /// True while the worker thread runs.
    pub fn is_running(&self) -> bool {
        self.join.as_ref().is_some_and(|j| !j.is_finished())
    }

    /// Stops the worker and waits for it.
    pub fn shutdown(&mut self) {
        let _ = self.tx.send(Command::Shutdown);
        if let Some(j) = self.join.take() {
            let _ = j.join();
        }
    }
}

impl Drop for SimHandle {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// At most this many history entries are kept when the UI does not drain them.
const HISTORY_CAP: usize = 200_000;

/// How far the solver may fall behind the paced schedule before the schedule is moved (so a
/// slow stretch is not followed by a burst at full speed).
pub const MAX_PACING_LAG: Duration = Duration::from_millis(250);

/// The speed a requested `speed` means: non-positive and infinite values run as fast as
/// possible (`f64::INFINITY`).
fn effective_speed(speed: f64) -> f64 {
    if speed > 0.0 { speed } else { f64::INFINITY }
}

struct Worker<M: RodModel> {
    model: M,
    factory: ModelFactory<M>,
    rx: Receiver<Command>,
    shared: Arc<Shared>,
    wake: Box<dyn Fn() + Send>,
    stats: SimStats,
    /// The speed set at spawn; a reset returns to it.
    default_speed: f64,
    /// The coupling k_c in force.
    coupling: f64,
    /// Commands handled so far.
    handled: u64,
    error: Option<String>,
    record_every: Option<Every>,
    pending_reset: bool,
    step_requested: bool,
    /// Wall-clock start and simulated time at the start of the current running stretch.
    run_started: Option<(Instant, f64)>,
    /// The last good snapshot.
    last: Arc<RodSnapshot>,
    /// End of the previous step while running (for the real-time factor).
    last_step_end: Option<Instant>,
    /// Wall time between step ends while running, exponentially averaged (s).
    wall_per_step_s: f64,
    /// The turn that shows the scene with its weight down ([`gravity_up`]); `None`
    /// without gravity: snapshots as simulated.
    display: Option<Quat>,
}

/// `snap` turned by the display rotation `display` ([`gravity_up`]), or as simulated.
fn turned_for_display(snap: RodSnapshot, display: Option<Quat>) -> RodSnapshot {
    match display {
        Some(q) => rotated(&snap, q),
        None => snap,
    }
}

enum Flow {
    Continue,
    Stop,
}

impl<M: RodModel> Worker<M> {
    fn run(mut self) {
        loop {
            // Apply everything queued.
            loop {
                match self.rx.try_recv() {
                    Ok(cmd) => {
                        if let Flow::Stop = self.handle(cmd) {
                            return;
                        }
                    }
                    Err(mpsc::TryRecvError::Empty) => break,
                    Err(mpsc::TryRecvError::Disconnected) => return,
                }
            }
            let at_rest = self.model.is_at_rest();
            if at_rest != self.stats.at_rest {
                self.stats.at_rest = at_rest;
                self.publish(None);
            }
            let idle = !self.step_requested && (self.stats.paused || at_rest);
            if idle {
                self.run_started = None;
                self.last_step_end = None;
                // Sleep until a command arrives.
                match self.rx.recv() {
                    Ok(cmd) => {
                        if let Flow::Stop = self.handle(cmd) {
                            return;
                        }
                    }
                    Err(_) => return,
                }
                continue;
            }
            self.step_once();
            if let Some(wait) = self.pacing_wait() {
                match self.rx.recv_timeout(wait) {
                    Ok(cmd) => {
                        if let Flow::Stop = self.handle(cmd) {
                            return;
                        }
                    }
                    Err(RecvTimeoutError::Timeout) => {}
                    Err(RecvTimeoutError::Disconnected) => return,
                }
            }
        }
    }

    /// How long to wait before the next step to hold the target speed.
    fn pacing_wait(&mut self) -> Option<Duration> {
        let speed = self.stats.speed;
        if !(speed.is_finite() && speed > 0.0) || self.stats.paused {
            return None;
        }
        let t = self.last.observables.t;
        let now = Instant::now();
        let (start, t0) = *self.run_started.get_or_insert((now, t));
        let due = start + Duration::from_secs_f64(((t - t0) / speed).max(0.0));
        if now > due + MAX_PACING_LAG {
            // Behind schedule: start a new schedule here instead of catching up later.
            self.run_started = Some((now, t));
            return None;
        }
        due.checked_duration_since(now)
    }

    fn handle(&mut self, cmd: Command) -> Flow {
        self.handled += 1;
        let loading = self.model.loading_mut();
        match cmd {
            Command::SetDTarget(d) if d.is_finite() => {
                // Stored as the clamp will drive it, raised to the floor, so that the panel
                // shows the target the clamp goes to.
                loading.d_target = d.max(loading.d_min);
                loading.queue.clear();
            }
            Command::SetTwistTarget(r) if r.is_finite() => loading.twist_target_turns = r,
            Command::SetCoupling(k) if k.is_finite() => {
                self.model.set_coupling(k);
                self.coupling = k;
            }
            Command::SetRate(v) if v.is_finite() && v > 0.0 => loading.rate_m_per_s = v,
            Command::SetEnvironment(env) => {
                if let Err(e) = self.model.set_environment(env) {
                    self.error = Some(e);
                }
            }
            Command::Sweep {
                d_end,
                return_sweep,
            } if d_end.is_finite() => {
                loading.d_target = d_end.max(loading.d_min);
                loading.queue = if return_sweep {
                    vec![loading.d_min]
                } else {
                    Vec::new()
                };
            }
            Command::Pause => self.stats.paused = true,
            Command::Play => {
                self.stats.paused = false;
                self.error = None;
            }
            Command::Step => self.step_requested = true,
            Command::SetSpeed(s) if !s.is_nan() => {
                self.stats.speed = effective_speed(s);
                self.run_started = None;
            }
            Command::Reset(scene) => match (self.factory)(&scene) {
                Ok(model) => {
                    self.model = model;
                    self.display = gravity_up(&self.model.snapshot(), scene.gravity.into());
                    self.coupling = scene.rod.coupling;
                    self.error = None;
                    self.step_requested = false;
                    self.wall_per_step_s = 0.0;
                    self.stats = SimStats {
                        speed: self.default_speed,
                        ..SimStats::default()
                    };
                    self.restart();
                    return Flow::Continue;
                }
                Err(e) => self.error = Some(format!("reset failed: {e}")),
            },
            Command::Record(k) => self.record_every = k.and_then(Every::new),
            Command::Shutdown => return Flow::Stop,
            // Non-finite or non-positive values: ignored, but the count is published.
            _ => {}
        }
        self.run_started = None;
        self.publish(None);
        Flow::Continue
    }

    fn step_once(&mut self) {
        self.step_requested = false;
        let t0 = Instant::now();
        let result = self.model.step();
        let ms = t0.elapsed().as_secs_f64() * 1e3;
        self.stats.ms_per_step = if self.stats.steps == 0 {
            ms
        } else {
            0.9 * self.stats.ms_per_step + 0.1 * ms
        };
        match result {
            Ok(_) => {
                self.stats.steps += 1;
                self.error = None;
                let dt = self.model.time_step_s();
                let now = Instant::now();
                if let Some(prev) = self.last_step_end {
                    // Average the wall time per step, not its inverse: one step taken at once
                    // after a wait must not read as a burst of a thousand times real time.
                    let wall = now.duration_since(prev).as_secs_f64().max(1e-9);
                    self.wall_per_step_s = if self.wall_per_step_s > 0.0 {
                        0.9 * self.wall_per_step_s + 0.1 * wall
                    } else {
                        wall
                    };
                    self.stats.real_time_factor = dt / self.wall_per_step_s;
                }
                self.last_step_end = Some(now);
                let snap = Arc::new(self.snapshot());
                self.record(&snap);
                self.publish(Some(snap));
            }
            Err(e) => {
                self.error = Some(e);
                self.stats.paused = true;
                // The model keeps the end of the last accepted substep, which may be past the
                // last published step: show that state, the one Play goes on from.
                let snap = Arc::new(self.snapshot());
                self.publish(Some(snap));
            }
        }
    }

    fn record(&mut self, snap: &Arc<RodSnapshot>) {
        let keep = self
            .record_every
            .is_some_and(|every| every.includes(self.stats.steps));
        let mut history = lock(&self.shared.history);
        if history.len() >= HISTORY_CAP {
            history.drain(..HISTORY_CAP / 2);
        }
        history.push(HistoryEntry {
            observables: snap.observables,
            direction: snap.direction,
            snapshot: keep.then(|| snap.clone()),
            reset: std::mem::take(&mut self.pending_reset),
        });
    }

    /// Publishes the model's initial state as a new history trace.
    fn restart(&mut self) {
        self.stats.steps = 0;
        self.run_started = None;
        self.pending_reset = true;
        let snap = Arc::new(self.snapshot());
        self.record(&snap);
        self.publish(Some(snap));
    }

    /// The model's snapshot, turned for display.
    fn snapshot(&self) -> RodSnapshot {
        turned_for_display(self.model.snapshot(), self.display)
    }

    fn publish(&mut self, snapshot: Option<Arc<RodSnapshot>>) {
        if let Some(s) = snapshot {
            self.last = s;
        }
        let frame = SimFrame {
            snapshot: self.last.clone(),
            stats: self.stats.clone(),
            loading: self.model.loading().clone(),
            coupling: self.coupling,
            environment: self.model.environment(),
            error: self.error.clone(),
            commands_handled: self.handled,
        };
        *lock(&self.shared.latest) = Some(Arc::new(frame));
        if !self.shared.wake_pending.swap(true, Ordering::AcqRel) {
            (self.wake)();
        }
    }
}
