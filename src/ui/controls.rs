//! The live control values, the commands a change of them sends to the worker, and the
//! copy back from the worker's published state (so what the panel shows is what the
//! simulation does).

use crate::scenario::Scene;
use crate::sim_thread::{Command, SimFrame};

/// The playback speed the viewer starts (and resets) at: simulated seconds per wall second.
/// The paper's sweeps (Fig. 7: 384 s simulated) then take about 26 s to watch.
pub const DEFAULT_SPEED: f64 = 15.0;

/// The speed slider's range (× real time); "as fast as possible" is a separate toggle.
pub const SPEED_RANGE: std::ops::RangeInclusive<f64> = 0.1..=200.0;

/// Values of the live controls (the sliders' state).
#[derive(Clone, Debug, PartialEq)]
pub struct Controls {
    /// End-shortening target d (normalized by L).
    pub d_target: f64,
    /// Twist target R (turns of the moving clamp).
    pub twist_target_turns: f64,
    /// Tension–torsion coupling k_c (–).
    pub coupling: f64,
    /// Clamp speed |ḋ| (m/s).
    pub rate_m_per_s: f64,
    /// Far end of an automatic sweep (normalized by L).
    pub sweep_d_end: f64,
    /// The sweep comes back to d = 0.
    pub sweep_return: bool,
    /// Simulated seconds per wall second while [`Self::max_speed`] is off (finite, > 0).
    pub speed: f64,
    /// Run as fast as the solver can (the speed slider is then not in force).
    pub max_speed: bool,
    /// Time stopped.
    pub paused: bool,
}

impl Controls {
    /// The controls' start values for `scene`: the scene's targets (the worker's first frame
    /// replaces them by what it does), the default playback speed, playing.
    pub fn from_scene(scene: &Scene) -> Self {
        Controls {
            d_target: scene.loading.d_end,
            twist_target_turns: scene.loading.twist_turns,
            coupling: scene.rod.coupling,
            rate_m_per_s: scene.loading.rate_m_per_s,
            sweep_d_end: scene.loading.d_end,
            sweep_return: scene.loading.return_sweep,
            speed: DEFAULT_SPEED,
            max_speed: false,
            paused: false,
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
        if frame.stats.speed.is_finite() {
            self.speed = frame.stats.speed;
            self.max_speed = false;
        } else {
            self.max_speed = true;
        }
    }
}
