//! Equilibria of the clamped rod: the static form of the paper's equations (eq. 6–7 with
//! v = ω = 0, constitutive law eq. 1, 5, 19), traced over the end shortening d by
//! pseudo-arclength continuation, with a stability index per point and the bifurcation
//! points where branches meet (the red curves of the paper's Fig. 4, 6, 7, 8, which the
//! paper takes from its ref. 21).

/// One equilibrium on a branch, normalized as the dynamic observables (eq. 13, 15, 16, 22).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BranchPoint {
    /// End shortening d (fraction of L).
    pub d: f64,
    /// End tension P = f3(0) L²/(4π²A), tension positive (eq. 13).
    pub p: f64,
    /// End torque T = q3(0) L/(2πA) (eq. 15).
    pub t: f64,
    /// Strain energy U = L/(4π²A) ∫ S_e ds (eq. 16).
    pub u: f64,
    /// Bending part of U.
    pub u_b: f64,
    /// Torsion part of U.
    pub u_t: f64,
    /// Loop angle φ (eq. 22, rad).
    pub phi: f64,
    /// Twist Tw (turns).
    pub tw: f64,
    /// Writhe Wr (turns), followed continuously along the branch.
    pub wr: f64,
    /// Number of unstable directions (conjugate points in (0, L)); 0 means stable.
    pub unstable_modes: u32,
}

impl BranchPoint {
    /// True when the equilibrium has no unstable direction.
    pub fn stable(&self) -> bool {
        self.unstable_modes == 0
    }
}

/// A branch of equilibria, points in continuation order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Branch {
    /// The paper's label: "1", "2" (planar modes) or "O" (out of plane).
    pub label: String,
    /// The points in order along the branch.
    pub points: Vec<BranchPoint>,
}

/// What happens at a special point of a branch.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpecialKind {
    /// Two branches meet; the stability changes without a turn in d (the paper's triangle).
    Bifurcation,
    /// The branch turns back in d (limit point).
    Fold,
}

/// A located bifurcation or fold.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpecialPoint {
    /// Bifurcation or fold.
    pub kind: SpecialKind,
    /// Index into [`BranchSet::branches`] of the branch it was found on.
    pub branch: usize,
    /// The equilibrium there.
    pub point: BranchPoint,
}

/// Every branch traced for one rod and twist, with the special points found on them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BranchSet {
    /// The branches.
    pub branches: Vec<Branch>,
    /// Bifurcations and folds.
    pub special: Vec<SpecialPoint>,
}

mod continuation;
mod onset;
mod segments;
mod shooting;

pub use continuation::{BranchEnd, ContinuationOptions, loop_angle};
pub use onset::{Onset, P_SCAN};
pub use shooting::{Detail, EndClamp, ShapeNode, Shot, StaticRod, right_jacobian_inverse};

use crate::rod::{RodError, RodParams};
use continuation::{Located, Solved, Traced, Tracer, Unknowns, along_d};
use segments::System;

/// Why the equilibria could not be traced.
#[derive(Debug, thiserror::Error)]
pub enum EquilibriumError {
    /// The rod parameters are invalid.
    #[error(transparent)]
    Rod(#[from] RodError),
    /// The branches start from the straight rod, which intrinsic bending rules out.
    #[error(
        "rod.intrinsic_curvature: the equilibrium branches start from the straight rod, which \
         is not an equilibrium when κ0 has bending components (κ01 or κ02 ≠ 0)"
    )]
    IntrinsicBending,
    /// An option is out of range.
    #[error("equilibrium option {field}: {reason}")]
    Option {
        /// The option's name.
        field: &'static str,
        /// Why it was refused.
        reason: String,
    },
    /// Newton did not converge at a fixed end shortening.
    #[error("no equilibrium converged at d = {d} from the given guess")]
    NotConverged {
        /// The end shortening asked for.
        d: f64,
    },
    /// The straight rod does not buckle in the scanned range of tension.
    #[error("the straight rod has no buckling load for P in [{lo}, {hi}] (twist {twist} turns)")]
    NoOnset {
        /// Lowest tension scanned.
        lo: f64,
        /// Highest tension scanned.
        hi: f64,
        /// The twist R.
        twist: f64,
    },
}

/// What [`trace_with`] reports for every equilibrium it visits: the branch index (in the
/// order branches are traced, before duplicates are dropped), the point and its shape.
pub type Visit<'a> = dyn FnMut(usize, &BranchPoint, &[ShapeNode]) + 'a;

/// How each traced branch ended, in [`BranchSet::branches`] order.
#[derive(Clone, Debug, Default)]
pub struct TraceReport {
    /// One entry per branch.
    pub ends: Vec<BranchEnd>,
    /// The buckling loads of the straight rod the primary branches start from.
    pub onsets: Vec<f64>,
}

/// Traces the equilibria of the clamped rod `rod` with `twist_turns` imposed turns: the
/// first `opts.modes` buckled branches of the straight rod, and the branches met at the
/// bifurcations found on them (up to `opts.max_branches` in all).
///
/// # Errors
/// Invalid rod or options, intrinsic bending, or no buckling load in the scanned range.
pub fn trace(
    rod: &RodParams,
    twist_turns: f64,
    opts: &ContinuationOptions,
) -> Result<(BranchSet, TraceReport), EquilibriumError> {
    trace_with(rod, twist_turns, opts, &mut |_, _, _| {})
}

fn check_options(opts: &ContinuationOptions) -> Result<(), EquilibriumError> {
    let bad = |field, reason: &str| {
        Err(EquilibriumError::Option {
            field,
            reason: reason.to_string(),
        })
    };
    if opts.steps < 20 {
        return bad("steps", "at least 20 integration steps are needed");
    }
    if !(opts.min_step > 0.0
        && opts.min_step <= opts.initial_step
        && opts.initial_step <= opts.max_step)
    {
        return bad("step", "need 0 < min_step ≤ initial_step ≤ max_step");
    }
    if !(opts.d_max > 0.0 && opts.d_max < 2.0) {
        return bad("d_max", "must lie in (0, 2)");
    }
    if opts.modes == 0 || opts.max_branches == 0 {
        return bad("modes", "at least one mode and one branch");
    }
    Ok(())
}

/// [`trace`], calling `visit` for every equilibrium found (with its shape).
///
/// # Errors
/// As [`trace`].
pub fn trace_with(
    rod: &RodParams,
    twist_turns: f64,
    opts: &ContinuationOptions,
    visit: &mut Visit<'_>,
) -> Result<(BranchSet, TraceReport), EquilibriumError> {
    rod.validate()?;
    check_options(opts)?;
    if !twist_turns.is_finite() {
        return Err(EquilibriumError::Option {
            field: "twist",
            reason: format!("{twist_turns} is not a finite number of turns"),
        });
    }
    let srod = StaticRod::new(rod, opts.steps);
    if srod.has_intrinsic_bending() {
        return Err(EquilibriumError::IntrinsicBending);
    }
    let clamp = EndClamp { twist_turns };
    let tracer = Tracer {
        system: System::new(&srod, clamp),
        opts,
    };
    let onsets = onset::onsets(&srod, &clamp, opts.modes);
    if onsets.is_empty() {
        return Err(EquilibriumError::NoOnset {
            lo: P_SCAN.1,
            hi: P_SCAN.0,
            twist: twist_turns,
        });
    }
    let mut pieces: Vec<Traced> = Vec::new();
    // Primary branches from the straight rod, unless an earlier one already ran into this
    // buckling load (a branch joining two loads, as with coupling).
    for o in &onsets {
        let reached = pieces.iter().any(|p| {
            p.points
                .last()
                .is_some_and(|l| l.point.d.abs() < 1e-3 && (l.point.p - o.tension).abs() < 1e-2)
        });
        if reached {
            continue;
        }
        let (x, chart) = tracer.system.joints_of_single_shot(&o.straight, 0.0);
        let direction = tracer.system.carry(&x, &chart, &o.direction).normalize();
        let straight = tracer.measure(&x, &chart, direction.clone(), 0.0);
        let index = pieces.len();
        let mut on_point = |s: &Solved| visit(index, &s.point, &s.nodes);
        on_point(&straight);
        let Some(traced) = start_along(&tracer, &straight, &direction, &mut on_point) else {
            continue;
        };
        let mut points = vec![straight];
        points.extend(traced.points);
        // The straight rod at its buckling load is marginal (its conjugate point sits at
        // s = L, where rounding puts it on either side): it takes the label of the branch
        // leaving it.
        if let [first, second, ..] = points.as_mut_slice() {
            first.point.unstable_modes = second.point.unstable_modes;
        }
        pieces.push(Traced { points, ..traced });
        if pieces.len() >= opts.max_branches {
            break;
        }
    }
    // Branches met at bifurcations of the first branch and of those switched to from it.
    // At d = 0 a branch meets the straight rod, which is not traced.
    let switchable = |l: &&Located| l.kind == SpecialKind::Bifurcation && l.at.point.d > 1e-3;
    let mut queue: Vec<Located> = pieces
        .first()
        .map(|p| p.special.iter().filter(switchable).cloned().collect())
        .unwrap_or_default();
    let mut used: Vec<nalgebra::DVector<f64>> = Vec::new();
    while let Some(bif) = queue.pop() {
        if pieces.len() >= opts.max_branches {
            break;
        }
        let Some(dir) = bif.other else { continue };
        let key = bif.at.x.rows(0, 7).into_owned();
        if used.iter().any(|u| (u - &key).norm() < 1e-3) {
            continue;
        }
        used.push(key);
        let index = pieces.len();
        let mut on_point = |s: &Solved| visit(index, &s.point, &s.nodes);
        on_point(&bif.at);
        let plus = first_point(&tracer, &bif.at, &dir);
        let minus = first_point(&tracer, &bif.at, &(-dir));
        // At a pitchfork both directions lead to mirror images of one branch: keep one.
        let mirrored = match (&plus, &minus) {
            (Some(a), Some(b)) => {
                (a.point.d - b.point.d).abs() < 1e-6 && (a.point.p - b.point.p).abs() < 1e-6
            }
            _ => false,
        };
        let plus = plus.map(|f| tracer.trace(f, &mut on_point));
        let minus = if mirrored {
            None
        } else {
            minus.map(|f| tracer.trace(f, &mut on_point))
        };
        let merged = match (plus, minus) {
            (Some(p), Some(m)) => {
                let mut points: Vec<Solved> = m.points.into_iter().rev().collect();
                points.push(bif.at.clone());
                points.extend(p.points);
                let mut special = m.special;
                special.extend(p.special);
                Traced {
                    points,
                    special,
                    end: p.end,
                }
            }
            (Some(p), None) | (None, Some(p)) => with_start(&bif.at, p),
            (None, None) => continue,
        };
        queue.extend(merged.special.iter().filter(switchable).cloned());
        pieces.push(merged);
    }
    // Labels: planar branches numbered, spatial ones "O".
    let mut set = BranchSet::default();
    let mut report = TraceReport {
        onsets: onsets.iter().map(|o| o.tension).collect(),
        ..TraceReport::default()
    };
    let (mut planar_count, mut spatial_count) = (0, 0);
    for (index, piece) in pieces.into_iter().enumerate() {
        let Traced {
            points,
            special,
            end,
        } = piece;
        // Planar when nearly all points are (the ends of a branch switched to at a
        // bifurcation may sit a hair off the plane).
        let planar_points = points.iter().filter(|s| s.planar).count();
        let planar = planar_points * 20 >= points.len() * 19;
        let label = if planar {
            planar_count += 1;
            planar_count.to_string()
        } else {
            spatial_count += 1;
            if spatial_count == 1 {
                "O".to_string()
            } else {
                format!("O{spatial_count}")
            }
        };
        for l in special {
            set.special.push(SpecialPoint {
                kind: l.kind,
                branch: index,
                point: l.at.point,
            });
        }
        set.branches.push(Branch {
            label,
            points: points.into_iter().map(|s| s.point).collect(),
        });
        report.ends.push(end);
    }
    Ok((set, report))
}

/// The first point of a branch leaving the converged `at` in the direction `dir`.
fn first_point(tracer: &Tracer<'_>, at: &Solved, dir: &Unknowns) -> Option<Solved> {
    tracer
        .step_along(at, dir, tracer.opts.initial_step)
        .ok()
        .map(|(first, _, _)| first)
}

/// The scaled unknowns x (eq. 13/15 units: M0 L/(2πA), F L²/(4π²A)) of a shape, read off
/// its first node (where body and inertial frames coincide).
pub fn unknowns_of(rod: &RodParams, nodes: &[ShapeNode]) -> Option<[f64; 6]> {
    let n = nodes.first()?;
    let srod = StaticRod::new(rod, 1);
    let (ms, fs) = (srod.moment_scale(), srod.force_scale());
    let (q, f) = (n.moment, n.force);
    Some([q.x / ms, q.y / ms, q.z / ms, f.x / fs, f.y / fs, f.z / fs])
}

/// The equilibrium at exactly end shortening `d`, by Newton from the unknowns `guess`
/// (e.g. [`unknowns_of`] a nearby branch point): its observables and shape. The writhe is
/// the Gauss integral of the centerline closed along the clamp axis (meaningful for d < 1).
///
/// # Errors
/// Invalid rod or options, or no convergence from `guess`.
pub fn solve_at(
    rod: &RodParams,
    twist_turns: f64,
    opts: &ContinuationOptions,
    guess: &[f64; 6],
    d: f64,
) -> Result<(BranchPoint, Vec<ShapeNode>), EquilibriumError> {
    rod.validate()?;
    check_options(opts)?;
    let srod = StaticRod::new(rod, opts.steps);
    let tracer = Tracer {
        system: System::new(&srod, EndClamp { twist_turns }),
        opts,
    };
    let (pred, chart) = tracer.system.joints_of_single_shot(guess, d);
    let e_d = along_d(pred.len());
    let c = tracer
        .correct(&pred, &chart, &e_d)
        .map_err(|_| EquilibriumError::NotConverged { d })?;
    let mut s = tracer.measure(&c.x, &chart, e_d, 0.0);
    let positions: Vec<_> = s.nodes.iter().map(|n| n.position).collect();
    s.point.wr = crate::observe::writhe_gauss(&positions, &nalgebra::Vector3::z());
    Ok((s.point, s.nodes))
}

/// Starts a branch at the converged `at` in the direction `dir` and traces it.
fn start_along(
    tracer: &Tracer<'_>,
    at: &Solved,
    dir: &Unknowns,
    on_point: &mut dyn FnMut(&Solved),
) -> Option<Traced> {
    first_point(tracer, at, dir).map(|first| tracer.trace(first, on_point))
}

fn with_start(at: &Solved, t: Traced) -> Traced {
    let mut points = vec![at.clone()];
    points.extend(t.points);
    Traced {
        points,
        special: t.special,
        end: t.end,
    }
}
