//! The equilibrium branches drawn under the live P–d trace: traced in a background thread for
//! the current twist R and coupling k_c, cached per (R, k_c), and turned into plot data by a
//! pure function ([`branch_plot`]).
//!
//! The window thread calls [`Equilibria::update`] every frame with the live targets. A target
//! that is cached is shown at once; one that is not is requested once it has stayed unchanged
//! for [`DEBOUNCE`] (so dragging a slider does not queue a trace per pixel). The worker takes
//! only the newest request waiting in its channel, so a stale request never delays a new one.
//!
//! The presets' branches ship with the viewer ([`SHIPPED`], text files in
//! `src/ui/preset_branches/`, written by [`BranchPlot::to_text`] from the reduced trace and
//! checked against a fresh one by `tests/it/ui_equilibria.rs`): [`Equilibria::seed_shipped`]
//! puts them in the cache, so a preset shows its branches on its first frame.

use crate::equilibrium::{self, BranchSet, ContinuationOptions, SpecialKind};
use crate::rod::RodParams;
use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::mpsc::{self, Receiver, Sender};
use std::time::{Duration, Instant};

/// How long R and k_c must stay unchanged before a trace is requested.
pub const DEBOUNCE: Duration = Duration::from_millis(300);

/// Branch points with |P| above this (normalized tension, eq. 13) are cut off: the branches
/// run to P ≈ −12 near d = 1.7, which would squash the live trace's scale.
pub const P_CLIP: f64 = 12.0;

/// Resolution of the cache key in turns (R) and in k_c.
const KEY_QUANTUM: f64 = 1e-6;

/// A tracer: rod parameters (with the live k_c) and twist R (turns) to branches, or the
/// error as text.
pub type TraceFn = dyn Fn(&RodParams, f64) -> Result<BranchSet, String> + Send + Sync;

/// The tracer the viewer refines with: [`equilibrium::trace`] with [`ContinuationOptions::reduced`].
pub fn reduced_trace(rod: &RodParams, twist_turns: f64) -> Result<BranchSet, String> {
    equilibrium::trace(rod, twist_turns, &ContinuationOptions::reduced())
        .map(|(set, _)| set)
        .map_err(|e| e.to_string())
}

/// A coarser trace than [`reduced_trace`] (half the RK4 steps, twice the sampling
/// distances), about twice as fast: the viewer shows it first and replaces it by the reduced
/// trace when that is done. It may miss bifurcation points the reduced trace finds.
pub fn preview_trace(rod: &RodParams, twist_turns: f64) -> Result<BranchSet, String> {
    let opts = ContinuationOptions {
        steps: 100,
        initial_step: 0.03,
        max_step: 0.12,
        d_resolution: 0.08,
        p_resolution: 0.4,
        ..ContinuationOptions::reduced()
    };
    equilibrium::trace(rod, twist_turns, &opts)
        .map(|(set, _)| set)
        .map_err(|e| e.to_string())
}

/// One run of consecutive branch points of the same stability, in plot coordinates.
#[derive(Clone, Debug, PartialEq)]
pub struct BranchRun {
    /// Index of the branch in the traced [`BranchSet`].
    pub branch: usize,
    /// No unstable direction along the run (drawn solid; unstable runs dashed).
    pub stable: bool,
    /// (d, P) points, d as a fraction of L and P normalized (eq. 13).
    pub points: Vec<[f64; 2]>,
}

/// What the P–d plot draws of a [`BranchSet`].
#[derive(Clone, Debug, Default, PartialEq)]
pub struct BranchPlot {
    /// Stability runs of every branch; consecutive runs of a branch share their end point.
    pub runs: Vec<BranchRun>,
    /// (d, P) of every bifurcation point inside the clip band.
    pub bifurcations: Vec<[f64; 2]>,
    /// Each branch's label ("1", "2", "O") at its last point inside the clip band.
    pub labels: Vec<(String, [f64; 2])>,
}

/// Splits `points` where |P| leaves `p_clip`, ending and starting runs on the band's edge.
fn clip_runs(points: &[[f64; 2]], p_clip: f64) -> Vec<Vec<[f64; 2]>> {
    let inside = |q: &[f64; 2]| q[1].is_finite() && q[1].abs() <= p_clip;
    // Where the segment a→b crosses the band's edge.
    let cross = |a: [f64; 2], b: [f64; 2]| {
        let edge = if b[1] > p_clip || a[1] > p_clip {
            p_clip
        } else {
            -p_clip
        };
        let s = (edge - a[1]) / (b[1] - a[1]);
        [a[0] + s * (b[0] - a[0]), edge]
    };
    let mut runs = Vec::new();
    let mut run: Vec<[f64; 2]> = Vec::new();
    for (i, &q) in points.iter().enumerate() {
        let prev = i.checked_sub(1).map(|j| points[j]);
        match (inside(&q), prev) {
            (true, Some(a)) if run.is_empty() && a[1].is_finite() && q[1].is_finite() => {
                run.push(cross(a, q));
                run.push(q);
            }
            (true, _) => run.push(q),
            (false, Some(a)) if !run.is_empty() => {
                if q[1].is_finite() {
                    run.push(cross(a, q));
                }
                runs.push(std::mem::take(&mut run));
            }
            (false, _) => {}
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs.retain(|r| r.len() >= 2);
    runs
}

/// The plot data of `set`: each branch cut into runs of equal stability (each run shares its
/// end point with the next, so a branch stays connected), then clipped to |P| ≤ `p_clip`; the
/// bifurcation points and the branch labels inside the band.
pub fn branch_plot(set: &BranchSet, p_clip: f64) -> BranchPlot {
    let mut out = BranchPlot::default();
    for (b, branch) in set.branches.iter().enumerate() {
        let pts = &branch.points;
        let mut start = 0;
        let mut last_inside = None;
        for i in 1..=pts.len() {
            if i < pts.len() && pts[i].stable() == pts[start].stable() {
                continue;
            }
            let end = (i + 1).min(pts.len());
            let xy: Vec<[f64; 2]> = pts[start..end].iter().map(|q| [q.d, q.p]).collect();
            for points in clip_runs(&xy, p_clip) {
                last_inside = points.last().copied();
                out.runs.push(BranchRun {
                    branch: b,
                    stable: pts[start].stable(),
                    points,
                });
            }
            start = i;
        }
        if let Some(at) = last_inside {
            out.labels.push((branch.label.clone(), at));
        }
    }
    out.bifurcations = set
        .special
        .iter()
        .filter(|s| s.kind == SpecialKind::Bifurcation && s.point.p.abs() <= p_clip)
        .map(|s| [s.point.d, s.point.p])
        .collect();
    out
}

impl BranchPlot {
    /// The plot data as text, one item a line: `run BRANCH STABLE(0|1) d p d p …`,
    /// `bif d p`, `label NAME d p` (numbers to 7 significant digits).
    pub fn to_text(&self) -> String {
        use std::fmt::Write as _;
        let mut out = String::new();
        for r in &self.runs {
            let _ = write!(out, "run {} {}", r.branch, u8::from(r.stable));
            for [d, p] in &r.points {
                let _ = write!(out, " {d:.6e} {p:.6e}");
            }
            out.push('\n');
        }
        for [d, p] in &self.bifurcations {
            let _ = writeln!(out, "bif {d:.6e} {p:.6e}");
        }
        for (name, [d, p]) in &self.labels {
            let _ = writeln!(out, "label {name} {d:.6e} {p:.6e}");
        }
        out
    }

    /// Parses [`Self::to_text`]'s form; `None` on any malformed line.
    pub fn from_text(text: &str) -> Option<BranchPlot> {
        let mut out = BranchPlot::default();
        let pairs = |words: &[&str]| -> Option<Vec<[f64; 2]>> {
            if !words.len().is_multiple_of(2) {
                return None;
            }
            words
                .chunks(2)
                .map(|c| Some([c[0].parse().ok()?, c[1].parse().ok()?]))
                .collect()
        };
        for line in text.lines().filter(|l| !l.trim().is_empty()) {
            let words: Vec<&str> = line.split_whitespace().collect();
            match words.as_slice() {
                ["run", branch, stable, rest @ ..] => out.runs.push(BranchRun {
                    branch: branch.parse().ok()?,
                    stable: match *stable {
                        "1" => true,
                        "0" => false,
                        _ => return None,
                    },
                    points: pairs(rest)?,
                }),
                ["bif", rest @ ..] => out.bifurcations.push(*pairs(rest)?.first()?),
                ["label", name, rest @ ..] => {
                    out.labels
                        .push(((*name).to_string(), *pairs(rest)?.first()?));
                }
                _ => return None,
            }
        }
        Some(out)
    }
}

/// The branch plots shipped for the presets' rod (Table 1, `Scene::default().rod`): (twist R
/// in turns, coupling k_c, the plot's text). R = 0 serves `default`, `fig4`, `fig6` and
/// `fig8a`; R = 1 `fig7` and `fig8b`; k_c = 0.1 `fig10`.
pub const SHIPPED: &[(f64, f64, &str)] = &[
    (0.0, 0.0, include_str!("preset_branches/r0_kc0.txt")),
    (1.0, 0.0, include_str!("preset_branches/r1_kc0.txt")),
    (0.0, 0.1, include_str!("preset_branches/r0_kc0.1.txt")),
];

/// What the overlay has for the live targets.
#[derive(Clone, Debug, Default, PartialEq)]
pub enum BranchStatus {
    /// Nothing asked for yet.
    #[default]
    Idle,
    /// Waiting for the targets to settle, or for the worker's trace.
    Pending,
    /// The branches of the live targets.
    Ready(Arc<BranchPlot>),
    /// The trace failed; the error text.
    Failed(String),
}

/// Why the equilibrium branches, traced for the clamped rod under end loads alone
/// (docs/numerics.md §10), do not describe `scene`: the loads it leaves out, or `None`.
pub fn untraced_loads(scene: &crate::scenario::Scene) -> Option<String> {
    let mut left_out = Vec::new();
    if scene.gravity.norm() > 0.0 {
        left_out.push("gravity");
    }
    if scene.floor.is_some() {
        left_out.push("a floor");
    }
    if scene.thermal.temperature_k > 0.0 {
        left_out.push("thermal forces");
    }
    if scene.ends != crate::solver::Ends::default() {
        left_out.push("ends other than two clamps");
    }
    (!left_out.is_empty()).then(|| {
        format!(
            "they are traced for two clamps and end loads alone; this scene has {}",
            left_out.join(", ")
        )
    })
}

/// How long the branches of the live targets took to appear, measured from the moment the
/// targets took their values (the slider change, or the viewer's start), debounce included.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BranchLatency {
    /// Twist R of the targets (turns).
    pub twist_turns: f64,
    /// Coupling k_c of the targets.
    pub coupling: f64,
    /// Seconds to the first answer shown (the preview, or the only stage).
    pub first_s: Option<f64>,
    /// Seconds to the last stage's answer (the refinement); `None` while it is running.
    pub refined_s: Option<f64>,
}

/// Cache key: R (turns) and k_c, quantized.
type Key = (i64, i64);

fn key_of(twist_turns: f64, coupling: f64) -> Key {
    let q = |x: f64| (x / KEY_QUANTUM).round() as i64;
    (q(twist_turns), q(coupling))
}

struct Job {
    key: Key,
    generation: u64,
    rod: RodParams,
    twist_turns: f64,
}

struct Done {
    key: Key,
    generation: u64,
    /// The last stage's answer (no refinement follows).
    last: bool,
    result: Result<Arc<BranchPlot>, String>,
}

/// The background tracer and its cache (see the module doc).
pub struct Equilibria {
    jobs: Sender<Job>,
    results: Receiver<Done>,
    cache: HashMap<Key, Result<Arc<BranchPlot>, String>>,
    /// The rod the cache holds branches of, coupling set to 0 (k_c is in the key).
    rod: Option<RodParams>,
    /// Bumped when the rod changes; answers for an older rod are dropped.
    generation: u64,
    /// The live key and since when it has been unchanged.
    wanted: Option<(Key, Instant)>,
    /// The last key sent to the worker and not answered yet.
    in_flight: Option<Key>,
    traces: Arc<AtomicUsize>,
    /// Latency of the live targets' trace, when one was run for them.
    latency: Option<BranchLatency>,
}

impl Default for Equilibria {
    fn default() -> Self {
        Self::new()
    }
}

impl Equilibria {
    /// A worker tracing each request first with [`preview_trace`], then, unless a newer
    /// request is waiting, with [`reduced_trace`] (which replaces the preview).
    pub fn new() -> Self {
        Self::with_stages(vec![Arc::new(preview_trace), Arc::new(reduced_trace)])
    }

    /// A worker tracing with `tracer` (tests inject a fake one).
    pub fn with_tracer(tracer: Arc<TraceFn>) -> Self {
        Self::with_stages(vec![tracer])
    }

    /// A worker tracing each request with every tracer of `stages` in turn, each answer
    /// replacing the one before; a newer request waiting ends the refinement. Each stage
    /// counts as a trace in [`Self::traces_run`].
    pub fn with_stages(stages: Vec<Arc<TraceFn>>) -> Self {
        let (jobs, job_rx) = mpsc::channel::<Job>();
        let (done_tx, results) = mpsc::channel();
        let traces = Arc::new(AtomicUsize::new(0));
        let count = Arc::clone(&traces);
        let spawned = std::thread::Builder::new()
            .name("equilibria".into())
            .spawn(move || worker(&job_rx, &done_tx, &stages, &count));
        if let Err(e) = spawned {
            // The job channel's receiver is gone with the closure, so every request fails
            // with "the equilibrium thread has stopped", shown under the plot.
            eprintln!("hockle: cannot start the equilibrium thread: {e}");
        }
        Equilibria {
            jobs,
            results,
            cache: HashMap::new(),
            rod: None,
            generation: 0,
            wanted: None,
            in_flight: None,
            traces,
            latency: None,
        }
    }

    /// Makes `rod` (its coupling ignored) the rod the cache holds branches of; a new rod
    /// empties the cache and drops answers still coming for the old one.
    fn set_rod(&mut self, rod: &RodParams) {
        let base = RodParams {
            coupling: 0.0,
            ..rod.clone()
        };
        if self.rod.as_ref() != Some(&base) {
            self.rod = Some(base);
            self.generation += 1;
            self.cache.clear();
            self.in_flight = None;
            self.latency = None;
        }
    }

    /// When `rod` (its coupling ignored) is the presets' rod (Table 1), puts the shipped
    /// branch plots ([`SHIPPED`]) in the cache; returns how many were added.
    pub fn seed_shipped(&mut self, rod: &RodParams) -> usize {
        let table1 = RodParams {
            coupling: 0.0,
            ..crate::scenario::Scene::default().rod
        };
        let base = RodParams {
            coupling: 0.0,
            ..rod.clone()
        };
        if base != table1 {
            return 0;
        }
        self.set_rod(rod);
        let mut added = 0;
        for &(twist, coupling, text) in SHIPPED {
            if let Some(plot) = BranchPlot::from_text(text) {
                self.cache
                    .insert(key_of(twist, coupling), Ok(Arc::new(plot)));
                added += 1;
            }
        }
        added
    }

    /// Number of traces the worker has run (cache hits run none).
    pub fn traces_run(&self) -> usize {
        self.traces.load(Ordering::Relaxed)
    }

    /// How long the last traced targets took to get their branches (see [`BranchLatency`]);
    /// `None` when the live targets came from the cache.
    pub fn latency(&self) -> Option<BranchLatency> {
        self.latency
    }

    /// True while the live targets' branches are not there yet (debouncing or tracing).
    pub fn pending(&self) -> bool {
        matches!(self.status(), BranchStatus::Pending)
    }

    /// What there is for the live targets, after the last [`Self::update`].
    pub fn status(&self) -> BranchStatus {
        let Some((key, _)) = self.wanted else {
            return BranchStatus::Idle;
        };
        match self.cache.get(&key) {
            Some(Ok(plot)) => BranchStatus::Ready(Arc::clone(plot)),
            Some(Err(e)) => BranchStatus::Failed(e.clone()),
            None => BranchStatus::Pending,
        }
    }

    /// Takes the worker's answers, then asks for the branches of `rod` (its own coupling is
    /// ignored) with coupling k_c = `coupling` and twist R = `twist_turns` (turns) once they
    /// have stayed unchanged for [`DEBOUNCE`] up to `now` and are neither cached nor being
    /// traced. Returns the status for these targets.
    pub fn update(
        &mut self,
        rod: &RodParams,
        twist_turns: f64,
        coupling: f64,
        now: Instant,
    ) -> BranchStatus {
        self.set_rod(rod);
        let key = key_of(twist_turns, coupling);
        let since = match self.wanted {
            Some((k, t)) if k == key => t,
            _ => now,
        };
        if self.wanted.is_some_and(|(k, _)| k != key) {
            self.latency = None;
        }
        while let Ok(done) = self.results.try_recv() {
            if done.generation == self.generation {
                if done.key == key {
                    let s = now.saturating_duration_since(since).as_secs_f64();
                    let l = self.latency.get_or_insert(BranchLatency {
                        twist_turns,
                        coupling,
                        first_s: None,
                        refined_s: None,
                    });
                    l.first_s.get_or_insert(s);
                    if done.last {
                        l.refined_s = Some(s);
                    }
                }
                if done.last && self.in_flight == Some(done.key) {
                    self.in_flight = None;
                }
                // A failed refinement keeps the preview.
                let keep = !done.last
                    || done.result.is_ok()
                    || !matches!(self.cache.get(&done.key), Some(Ok(_)));
                if keep {
                    self.cache.insert(done.key, done.result);
                }
            }
        }
        self.wanted = Some((key, since));
        let settled = now.saturating_duration_since(since) >= DEBOUNCE;
        if settled && !self.cache.contains_key(&key) && self.in_flight != Some(key) {
            let job = Job {
                key,
                generation: self.generation,
                rod: RodParams {
                    coupling,
                    ..rod.clone()
                },
                twist_turns,
            };
            if self.jobs.send(job).is_ok() {
                self.in_flight = Some(key);
            } else {
                self.cache
                    .insert(key, Err("the equilibrium thread has stopped".into()));
            }
        }
        self.status()
    }
}

/// The worker: takes the newest job waiting, traces it stage by stage, sends each stage's
/// plot data back (a newer job waiting ends the stages early); ends when the
/// [`Equilibria`] is dropped.
fn worker(jobs: &Receiver<Job>, done: &Sender<Done>, stages: &[Arc<TraceFn>], count: &AtomicUsize) {
    let mut next = None;
    loop {
        let mut job = match next.take() {
            Some(job) => job,
            None => match jobs.recv() {
                Ok(job) => job,
                Err(_) => return,
            },
        };
        while let Ok(newer) = jobs.try_recv() {
            job = newer;
        }
        for (i, tracer) in stages.iter().enumerate() {
            count.fetch_add(1, Ordering::Relaxed);
            // A panicking tracer must not take the thread (and every later request) with it.
            let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                tracer(&job.rod, job.twist_turns)
            }))
            .unwrap_or_else(|_| Err("the equilibrium trace panicked".into()))
            .map(|set| Arc::new(branch_plot(&set, P_CLIP)));
            let last = i + 1 == stages.len();
            let sent = done.send(Done {
                key: job.key,
                generation: job.generation,
                last,
                result,
            });
            if sent.is_err() {
                return;
            }
            if !last && let Ok(newer) = jobs.try_recv() {
                // A newer request: drop the refinement (the preview stays) and serve it.
                next = Some(newer);
                break;
            }
        }
    }
}
