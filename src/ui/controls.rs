//! The live control values, the commands a change of them sends to the worker, and the
//! copy back from the worker's published state (so what the panel shows is what the
//! simulation does).

use crate::model::Environment;
use crate::rod::DragModel;
use crate::scenario::Scene;
use crate::sim_thread::{Command, SimFrame};
use crate::solver::DtMode;

/// The playback speed the viewer starts (and resets) at: simulated seconds per wall second.
/// The paper's sweeps (Fig. 7: 384 s simulated) then take about 26 s to watch.
pub const DEFAULT_SPEED: f64 = 15.0;

/// The speed slider's range (× real time); "as fast as possible" is a separate toggle.
pub const SPEED_RANGE: std::ops::RangeInclusive<f64> = 0.1..=200.0;

/// The end of the d sliders' range (normalized by L) where the scene sets no lower limit.
pub const D_SLIDER_MAX: f64 = 1.95;

/// Values of the live controls (the sliders' state).
#[derive(Clone, Debug, PartialEq)]
pub struct Controls {
    /// End-shortening target d (normalized by L).
    pub d_target: f64,
    /// The largest d the sliders offer: the viewer's 1.95, or where coaxial clamps would
    /// bring a tube with self-contact against itself ([`Scene::d_limit`]).
    pub d_max: f64,
    /// Twist target R (turns of the moving clamp).
    pub twist_target_turns: f64,
    /// Tension–torsion coupling k_c (–).
    pub coupling: f64,
    /// Clamp speed |ḋ| (m/s).
    pub rate_m_per_s: f64,
    /// Far end of an automatic sweep (normalized by L).
    pub sweep_d_end: f64,
    /// The sweep comes back to the floor d = 0.005 (`MIN_D_TARGET`).
    pub sweep_return: bool,
    /// Simulated seconds per wall second while [`Self::max_speed`] is off (finite, > 0).
    pub speed: f64,
    /// Run as fast as the solver can (the speed slider is then not in force).
    pub max_speed: bool,
    /// Time stopped.
    pub paused: bool,
    /// Magnitude of gravity |g| (m/s²).
    pub gravity_m_per_s2: f64,
    /// Direction of gravity (unit, inertial): the scene's, or across the clamp axis in the
    /// plane of the initial imperfection (−x) for a scene without gravity.
    pub gravity_direction: [f64; 3],
    /// Temperature of the thermal forces (K).
    pub temperature_k: f64,
    /// Whether the scene can take thermal forces (Stokes drag and fixed steps, docs/numerics.md
    /// §14): only then is the temperature a live control.
    pub temperature_live: bool,
}

impl Controls {
    /// The controls' start values for `scene`: the scene's targets (the worker's first frame
    /// replaces them by what it does), the default playback speed, playing.
    pub fn from_scene(scene: &Scene) -> Self {
        Controls {
            d_target: scene.loading.d_end.max(crate::simulation::MIN_D_TARGET),
            d_max: scene.d_limit().min(D_SLIDER_MAX),
            twist_target_turns: scene.loading.twist_turns,
            coupling: scene.rod.coupling,
            rate_m_per_s: scene.loading.rate_m_per_s,
            sweep_d_end: scene.loading.d_end,
            sweep_return: scene.loading.return_sweep,
            speed: DEFAULT_SPEED,
            max_speed: false,
            paused: false,
            gravity_m_per_s2: scene.gravity.norm(),
            gravity_direction: if scene.gravity.norm() > 0.0 {
                scene.gravity.normalize().into()
            } else {
                [-1.0, 0.0, 0.0]
            },
            temperature_k: scene.thermal.temperature_k,
            temperature_live: scene
                .fluid
                .as_ref()
                .is_some_and(|f| f.model == DragModel::Stokes)
                && scene.numerics.dt_mode == DtMode::Fixed,
        }
    }

    /// The gravity and temperature the controls ask for.
    pub fn environment(&self) -> Environment {
        Environment {
            gravity: self.gravity_direction.map(|c| c * self.gravity_m_per_s2),
            temperature_k: self.temperature_k,
        }
    }

    /// The speed to send for the current speed controls (`f64::INFINITY`: as fast as
    /// possible).
    pub fn speed_command(&self) -> f64 {
        if self.max_speed {
            f64::INFINITY
        } else {
            self.speed
        }
    }

    /// Commands that bring the worker from `old` to `self`.
    pub fn commands_since(&self, old: &Controls) -> Vec<Command> {
        let mut out = Vec::new();
        if self.rate_m_per_s != old.rate_m_per_s {
            out.push(Command::SetRate(self.rate_m_per_s));
        }
        if self.d_target != old.d_target {
            out.push(Command::SetDTarget(self.d_target));
        }
        if self.twist_target_turns != old.twist_target_turns {
            out.push(Command::SetTwistTarget(self.twist_target_turns));
        }
        if self.coupling != old.coupling {
            out.push(Command::SetCoupling(self.coupling));
        }
        if self.environment() != old.environment() {
            out.push(Command::SetEnvironment(self.environment()));
        }
        if self.speed_command() != old.speed_command() {
            out.push(Command::SetSpeed(self.speed_command()));
        }
        if self.paused != old.paused {
            out.push(if self.paused {
                Command::Pause
            } else {
                Command::Play
            });
        }
        out
    }

    /// Copies what the worker does into the controls: targets, rate, coupling, speed and
    /// paused state of `frame`. Call it only with a frame that reflects every command sent
    /// ([`SimFrame::commands_handled`] equal to the commands sent), or a change the worker
    /// has not seen yet would be undone on screen. The sweep settings are the panel's own.
    pub fn sync_from(&mut self, frame: &SimFrame) {
        self.d_target = frame.loading.d_target;
        self.twist_target_turns = frame.loading.twist_target_turns;
        self.rate_m_per_s = frame.loading.rate_m_per_s;
        self.coupling = frame.coupling;
        self.paused = frame.stats.paused;
        let g = frame.environment.gravity;
        let norm = g.iter().map(|c| c * c).sum::<f64>().sqrt();
        self.gravity_m_per_s2 = norm;
        if norm > 0.0 {
            self.gravity_direction = g.map(|c| c / norm);
        }
        self.temperature_k = frame.environment.temperature_k;
        if frame.stats.speed.is_finite() {
            self.speed = frame.stats.speed;
            self.max_speed = false;
        } else {
            self.max_speed = true;
        }
    }
}
