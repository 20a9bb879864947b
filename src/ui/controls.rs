//! The live control values and the commands a change of them sends to the worker.

use crate::scenario::Scene;
use crate::sim_thread::Command;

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
    /// Simulated seconds per wall second; 0 = as fast as possible.
    pub speed: f64,
    /// Time stopped.
    pub paused: bool,
}

impl Controls {
    /// The controls' start values for `scene`: the clamp stays at d = 0 until moved (the
    /// scene's sweep is offered by the sweep button), twist at the scene's R.
    pub fn from_scene(scene: &Scene) -> Self {
        Controls {
            d_target: 0.0,
            twist_target_turns: scene.loading.twist_turns,
            coupling: scene.rod.coupling,
            rate_m_per_s: scene.loading.rate_m_per_s,
            sweep_d_end: scene.loading.d_end,
            sweep_return: scene.loading.return_sweep,
            speed: 0.0,
            paused: false,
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
        if self.speed != old.speed {
            out.push(Command::SetSpeed(self.speed));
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
}
