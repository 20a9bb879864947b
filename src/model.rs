//! The rod model that the run loop ([`crate::run`]) and the viewer's worker
//! ([`crate::sim_thread`]) drive: [`RodModel`], implemented by the solver's [`Simulation`]
//! and, in the tests, by synthetic models.

use crate::observe::Observables;
use crate::simulation::{Loading, Simulation, StepReport};
use crate::snapshot::RodSnapshot;

/// The surroundings the viewer changes live: gravity and temperature.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Environment {
    /// Acceleration of gravity (m/s², inertial components); zero: no weight.
    pub gravity: [f64; 3],
    /// Temperature of the thermal forces (K); 0: none.
    pub temperature_k: f64,
}

/// What the run loop and the viewer's worker need of a rod simulation.
pub trait RodModel: Send + 'static {
    /// Advances one time step.
    ///
    /// # Errors
    /// The solver's message; the model keeps its last good state.
    fn step(&mut self) -> Result<StepReport, String>;
    /// The live loading targets.
    fn loading(&self) -> &Loading;
    /// The live loading targets, for changing.
    fn loading_mut(&mut self) -> &mut Loading;
    /// Sets the tension–torsion coupling k_c (–).
    fn set_coupling(&mut self, k_c: f64);
    /// A snapshot of the current state.
    fn snapshot(&self) -> RodSnapshot;
    /// True when the clamps have reached their targets and the rod is at rest.
    fn is_at_rest(&self) -> bool;
    /// The time step Δt (s).
    fn time_step_s(&self) -> f64;
    /// Gravity (m/s², inertial) and temperature (K) in force.
    fn environment(&self) -> Environment {
        Environment::default()
    }
    /// Sets gravity and temperature, from the next step on.
    ///
    /// # Errors
    /// Why the model cannot take them (naming the scene key); nothing changes.
    fn set_environment(&mut self, env: Environment) -> Result<(), String> {
        if env == self.environment() {
            Ok(())
        } else {
            Err("this model has no gravity or temperature to change".into())
        }
    }
    /// True when the loading protocol (targets and queue) is complete.
    fn protocol_done(&self) -> bool;
    /// The observables of the current state (the snapshot's, unless cheaper).
    fn observables(&self) -> Observables {
        self.snapshot().observables
    }
    /// The simulated time of the current state (s).
    fn time_s(&self) -> f64 {
        self.observables().t
    }
}

impl RodModel for Simulation {
    fn step(&mut self) -> Result<StepReport, String> {
        Simulation::step(self).map_err(|e| e.to_string())
    }
    fn loading(&self) -> &Loading {
        Simulation::loading(self)
    }
    fn loading_mut(&mut self) -> &mut Loading {
        Simulation::loading_mut(self)
    }
    fn set_coupling(&mut self, k_c: f64) {
        Simulation::set_coupling(self, k_c);
    }
    fn snapshot(&self) -> RodSnapshot {
        Simulation::snapshot(self)
    }
    fn is_at_rest(&self) -> bool {
        Simulation::is_at_rest(self)
    }
    fn time_step_s(&self) -> f64 {
        self.scene().numerics.dt_s
    }
    fn environment(&self) -> Environment {
        let scene = self.scene();
        Environment {
            gravity: scene.gravity.into(),
            temperature_k: scene.thermal.temperature_k,
        }
    }
    fn set_environment(&mut self, env: Environment) -> Result<(), String> {
        let old = self.environment();
        if !env.gravity.iter().all(|g| g.is_finite()) {
            return Err("gravity.g: every component must be a finite acceleration in m/s²".into());
        }
        if env.temperature_k != old.temperature_k {
            self.set_temperature(env.temperature_k)
                .map_err(|e| e.to_string())?;
        }
        if env.gravity != old.gravity {
            self.set_gravity(env.gravity.into())
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }
    fn protocol_done(&self) -> bool {
        Simulation::protocol_done(self)
    }
    fn observables(&self) -> Observables {
        Simulation::observables(self)
    }
    fn time_s(&self) -> f64 {
        self.solver().time()
    }
}
