//! Dynamic runs behind the figures: a preset scene (with the figure's overrides and, in
//! reduced mode, coarser steps) run to the end of its protocol, sampled every step as
//! (t, d, P, U, U_b, U_t, φ, K); and the detection of dynamic transitions from those series
//! alone (the kinetic energy K peaks where the rod jumps between equilibria).

use super::job::FigureOptions;
use crate::observe::{self, Normalization};
use crate::rod::RodParams;
use crate::scenario::Scene;
use crate::simulation::Simulation;
use anyhow::Context;
use std::ops::ControlFlow;

/// Grid step of the reduced (CI) runs (m); Table 1 uses 0.01 m. The time step stays at
/// Table 1's 0.1 s: at 0.15 s or more the fast sweep of `fig8a` fails its first step (the
/// clamp's start from rest on an inextensible, nearly straight rod).
pub const REDUCED_DS_M: f64 = 0.02;

/// One time level of a dynamic run, normalized as the paper (eq. 13, 16, 22).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Sample {
    /// Time t (s).
    pub t: f64,
    /// End shortening d (fraction of L).
    pub d: f64,
    /// End tension P (eq. 13).
    pub p: f64,
    /// Strain energy U (eq. 16).
    pub u: f64,
    /// Bending part of U.
    pub u_b: f64,
    /// Torsion part of U.
    pub u_t: f64,
    /// Loop angle φ (eq. 22, rad).
    pub phi: f64,
    /// Kinetic energy, normalized as U (by 4π²A/L).
    pub k: f64,
}

/// The preset `name` with `edit` applied (twist, coupling, d_end …) and, when `reduced`,
/// the coarse grid [`REDUCED_DS_M`]; validated.
pub fn preset_scene(
    name: &str,
    opts: &FigureOptions,
    edit: impl FnOnce(&mut Scene),
) -> anyhow::Result<Scene> {
    let mut scene = Scene::preset(name).with_context(|| format!("cannot load preset '{name}'"))?;
    // The paper's protocol: Table-1 steps, a failure reported where the paper's scheme has one.
    scene.numerics.dt_mode = crate::solver::DtMode::Fixed;
    edit(&mut scene);
    if opts.reduced {
        scene.rod.intervals = RodParams::intervals_for_ds(scene.rod.length_m, REDUCED_DS_M)
            .map_err(|e| anyhow::anyhow!("reduced grid step: {e}"))?;
    }
    scene
        .validate()
        .map_err(|e| anyhow::anyhow!("preset '{name}': {}: {}", e.key, e.reason))?;
    Ok(scene)
}

/// The sample of the current state of `sim`.
pub fn sample(sim: &Simulation) -> Sample {
    let o = sim.observables();
    let solver = sim.solver();
    let rod = &sim.scene().rod;
    let norm = Normalization {
        length_m: rod.length_m,
        bending_stiffness: rod.reference_bending_stiffness(),
    };
    let kinetic = observe::kinetic_energy(solver.state(), solver.constitutive(), solver.ds());
    Sample {
        t: o.t,
        d: o.d,
        p: o.end_tension,
        u: o.strain_energy,
        u_b: o.bending_energy,
        u_t: o.torsion_energy,
        phi: o.loop_angle,
        k: norm.energy(kinetic),
    }
}

/// Runs `scene` until its protocol is done, sampling the initial state and every step;
/// `visit(sim, sample)` sees each of them and may end the run early with `Break`.
///
/// # Errors
/// The simulation cannot be built, a step fails (the error names the scene, step and d), or
/// the protocol does not finish in four times its expected number of steps.
pub fn run(
    scene: &Scene,
    visit: impl FnMut(&Simulation, &Sample) -> ControlFlow<()>,
) -> anyhow::Result<Vec<Sample>> {
    let (samples, outcome) = run_partial(scene, visit)?;
    outcome.map(|()| samples)
}

/// As [`run`], but a failing step ends the run with the samples so far kept: returns them
/// and the failure (for a figure that can still show the run up to where it stopped).
///
/// # Errors
/// The simulation cannot be built.
pub fn run_partial(
    scene: &Scene,
    mut visit: impl FnMut(&Simulation, &Sample) -> ControlFlow<()>,
) -> anyhow::Result<(Vec<Sample>, anyhow::Result<()>)> {
    let mut sim = Simulation::new(scene)
        .with_context(|| format!("cannot set up the simulation of scene '{}'", scene.name))?;
    let max_steps = scene
        .expected_steps()
        .saturating_mul(4)
        .saturating_add(1000);
    let mut samples = Vec::with_capacity(scene.expected_steps() as usize + 2);
    let first = sample(&sim);
    samples.push(first);
    if visit(&sim, &first).is_break() {
        return Ok((samples, Ok(())));
    }
    while !sim.protocol_done() {
        if sim.steps() >= max_steps {
            let e = anyhow::anyhow!(
                "scene '{}': the protocol did not finish after {max_steps} steps",
                scene.name
            );
            return Ok((samples, Err(e)));
        }
        let d = sim.end_shortening();
        if let Err(e) = sim.step() {
            let e = anyhow::Error::new(e).context(format!(
                "scene '{}': step {} (d = {d:.4}) failed",
                scene.name,
                sim.steps() + 1
            ));
            return Ok((samples, Err(e)));
        }
        let s = sample(&sim);
        samples.push(s);
        if visit(&sim, &s).is_break() {
            break;
        }
    }
    Ok((samples, Ok(())))
}

/// Index of the largest d: the end of the way up of a sweep up and back.
pub fn turning_index(samples: &[Sample]) -> usize {
    samples
        .iter()
        .enumerate()
        .fold(
            (0, f64::MIN),
            |(bi, bd), (i, s)| {
                if s.d > bd { (i, s.d) } else { (bi, bd) }
            },
        )
        .0
}

/// A dynamic transition located in a run: the kinetic-energy burst around its peak.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    /// Last sample before the peak with K below the threshold.
    pub start: usize,
    /// Sample of the largest K.
    pub peak: usize,
    /// First sample after the peak with K below the threshold.
    pub end: usize,
}

/// Fraction of the peak kinetic energy that bounds a transition.
pub const TRANSITION_THRESHOLD: f64 = 0.02;

/// The transition with the largest kinetic energy among `samples[range]` (indices into
/// `samples`), bounded where K falls below [`TRANSITION_THRESHOLD`] of its peak; `None`
/// for an empty range or a rod that never moves.
///
/// A jump between equilibria releases strain energy into motion, so K peaks there by
/// orders of magnitude over the quasi-static drift (K ∝ ḋ²) of the rest of the run.
pub fn transition(samples: &[Sample], range: std::ops::Range<usize>) -> Option<Transition> {
    let range = range.start.min(samples.len())..range.end.min(samples.len());
    let peak = range
        .clone()
        .max_by(|&a, &b| samples[a].k.total_cmp(&samples[b].k))?;
    let k_peak = samples[peak].k;
    if !(k_peak > 0.0 && k_peak.is_finite()) {
        return None;
    }
    let quiet = |i: &usize| samples[*i].k < TRANSITION_THRESHOLD * k_peak;
    let start = (range.start..peak).rev().find(quiet).unwrap_or(range.start);
    let end = (peak + 1..range.end)
        .find(quiet)
        .unwrap_or(range.end.saturating_sub(1));
    Some(Transition { start, peak, end })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn series(k: &[f64]) -> Vec<Sample> {
        k.iter()
            .enumerate()
            .map(|(i, &k)| Sample {
                d: i as f64 * 0.1,
                k,
                ..Sample::default()
            })
            .collect()
    }

    #[test]
    fn the_transition_is_the_kinetic_energy_burst() {
        let s = series(&[1e-6, 1e-6, 1e-3, 0.5, 1.0, 0.3, 1e-3, 1e-6, 2e-6]);
        let tr = transition(&s, 0..s.len()).expect("a transition");
        assert_eq!((tr.start, tr.peak, tr.end), (2, 4, 6));
        // Restricted to a leg, the burst outside it is not seen.
        let tr = transition(&s, 7..9).expect("a transition");
        assert_eq!(tr.peak, 8);
        assert!(transition(&s, 3..3).is_none());
        assert!(transition(&series(&[0.0, 0.0]), 0..2).is_none());
    }

    #[test]
    fn the_turning_point_is_the_largest_d() {
        let mut s = series(&[0.0; 5]);
        s[3].d = 9.0;
        assert_eq!(turning_index(&s), 3);
    }
}
