//! A demo rod model for the viewer without the solver: synthetic geometry (not a solution of
//! the rod equations) that follows the live targets, so the window, the controls and the
//! plots can run and be tested before (or without) the core solver.

use hockle::model::{Environment, RodModel};
use hockle::observe::Observables;
use hockle::render::synthetic;
use hockle::scenario::Scene;
use hockle::simulation::{Loading, StepReport};
use hockle::snapshot::{RodSnapshot, SweepDirection};

/// Synthetic rod: the planar buckled shape whose span follows d, carrying the twist target.
pub struct DemoModel {
    loading: Loading,
    t_s: f64,
    d: f64,
    twist_turns: f64,
    coupling: f64,
    dt_s: f64,
    length_m: f64,
    direction: SweepDirection,
    /// Gravity and temperature as set (the demo's shape ignores them).
    environment: Environment,
}

impl DemoModel {
    /// The demo for `scene` (its length, time step and loading protocol; the first target
    /// is at most d = 0.5, where the demo shape is a large arch).
    pub fn new(scene: &Scene) -> Self {
        let l = &scene.loading;
        DemoModel {
            loading: Loading {
                d_target: l.d_end.min(0.5),
                rate_m_per_s: l.rate_m_per_s,
                twist_target_turns: l.twist_turns,
                twist_rate_turns_per_s: l.twist_rate_turns_per_s,
                queue: if l.return_sweep {
                    vec![0.0]
                } else {
                    Vec::new()
                },
                d_min: 0.0,
            },
            t_s: 0.0,
            d: 0.0,
            twist_turns: l.twist_turns,
            coupling: scene.rod.coupling,
            environment: Environment {
                gravity: scene.gravity.into(),
                temperature_k: scene.thermal.temperature_k,
            },
            dt_s: scene.numerics.dt_s,
            length_m: scene.rod.length_m,
            direction: SweepDirection::Hold,
        }
    }
}

fn approach(x: f64, target: f64, max_step: f64) -> f64 {
    if (target - x).abs() <= max_step {
        target
    } else {
        x + max_step * (target - x).signum()
    }
}

impl RodModel for DemoModel {
    fn step(&mut self) -> Result<StepReport, String> {
        self.t_s += self.dt_s;
        let step = self.loading.rate_m_per_s * self.dt_s / self.length_m;
        let old = self.d;
        self.d = approach(self.d, self.loading.d_target.clamp(0.0, 1.95), step);
        self.direction = if self.d > old {
            SweepDirection::Up
        } else if self.d < old {
            SweepDirection::Down
        } else {
            SweepDirection::Hold
        };
        if self.d == self.loading.d_target && !self.loading.queue.is_empty() {
            self.loading.d_target = self.loading.queue.remove(0);
        }
        self.twist_turns = approach(
            self.twist_turns,
            self.loading.twist_target_turns,
            self.loading.twist_rate_turns_per_s * self.dt_s,
        );
        Ok(StepReport {
            t: self.t_s,
            newton_iters: 0,
            substeps: 1,
        })
    }
    fn loading(&self) -> &Loading {
        &self.loading
    }
    fn loading_mut(&mut self) -> &mut Loading {
        &mut self.loading
    }
    fn set_coupling(&mut self, k_c: f64) {
        self.coupling = k_c;
    }
    fn snapshot(&self) -> RodSnapshot {
        let d = self.d.min(0.98);
        // Inextensible-looking amplitude: arc length of a(1 − cos) ≈ span + π²a²/span.
        let span = (1.0 - d) * self.length_m;
        let a = ((self.length_m - span).max(0.0) * span).sqrt() / std::f64::consts::PI;
        let mut s = synthetic::buckled(self.length_m, 100, d, a, self.twist_turns);
        let u_b: f64 = 2.0 * self.d;
        s.observables = Observables {
            t: self.t_s,
            d: self.d,
            end_tension: -1.0 - 0.3 * self.d,
            end_torque: 1.4 * self.twist_turns,
            strain_energy: u_b + 0.7 * self.twist_turns * self.twist_turns,
            bending_energy: u_b,
            torsion_energy: 0.7 * self.twist_turns * self.twist_turns,
            loop_angle: self.d * 1.5,
            twist: self.twist_turns,
            writhe: 0.0,
            closure_error: 0.0,
            newton_iters: 0,
            ..Observables::default()
        };
        s.direction = self.direction;
        s
    }
    fn is_at_rest(&self) -> bool {
        self.loading.queue.is_empty()
            && self.d == self.loading.d_target.clamp(0.0, 1.95)
            && self.twist_turns == self.loading.twist_target_turns
    }
    fn time_step_s(&self) -> f64 {
        self.dt_s
    }
    fn environment(&self) -> Environment {
        self.environment
    }
    fn set_environment(&mut self, env: Environment) -> Result<(), String> {
        self.environment = env;
        Ok(())
    }
    fn protocol_done(&self) -> bool {
        self.loading.queue.is_empty() && self.d == self.loading.d_target.clamp(0.0, 1.95)
    }
}
