//! Heading optimization: multi-start Nelder-Mead and particle swarm (argmin), structured polish.
//!
//! The search minimizes f(θ) = cond(M) + σ_max(M)² over θ ∈ [0, π)ⁿ (f is π-periodic in each θ_i).
//! f has a kink at its optimum (the top two eigenvalues of MᵀM meet on the floor n/(2R²)), where
//! derivative-free solvers stall. So every start is polished on the floor
//! ([`floor::FloorProblem`], a smooth problem solved by [`sqp::Sqp`] to machine precision), the
//! floor's Lagrangian dual supplies a global candidate, and [`kink::polish`] finds optima where
//! λ₁ = λ₂ sits above the floor (common for small irregular formations): on every start for
//! n ≤ 16, on the best distinct candidates otherwise.
//!
//! Determinism: every start draws from its own RNG seeded by (seed, start index), results are
//! reduced in start order, so the outcome is bit-identical for any thread count.

pub mod budget;
pub mod certify;
pub mod floor;
pub mod kink;
mod order;
pub mod problem;
pub mod sqp;

use crate::clock::Instant;
use crate::math;
use std::f64::consts::PI;

use argmin::core::{Executor, State};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::ParticleSwarm;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use crate::kinematics::tangential_headings;
use crate::objective::{Evaluation, Objective};
use budget::{KINK_MAX_MODULES, LARGE_KINK_GAP};
use floor::FloorProblem;
use problem::{BlockCost, HeadingCost};
use sqp::Sqp;

pub use budget::{Budget, SearchSummary, LARGE_FORMATION};
pub use order::{canonical_order, optimize};
use std::sync::atomic::{AtomicU64, Ordering};

/// Iteration limit of the minimum-norm Newton search for an isotropic floor point.
const FEASIBLE_POINT_ITERATIONS: usize = 60;

/// Relative constraint tolerance of that search (of the constraints' scale Σ_i ‖∂c/∂u_i‖∞).
const FEASIBLE_POINT_TOL: f64 = 1e-15;

/// Random floor-polish starts per requested start (they are cheap: O(n) per SQP iteration).
const FLOOR_STARTS_PER_START: u64 = 2;

/// Candidates within this much (in f) of the best one get the kink polish: a kink optimum lies a
/// little below a floor optimum (≲ 1e-2 in the cases seen), and raw Nelder-Mead end points stall
/// 1–2 above theirs.
const KINK_MARGIN: f64 = 2.0;

/// At most this many distinct polished candidates (floor points) get the kink polish, best first.
/// Two suffice: on all 38,957 polyhexes of 3–10 modules the default search (with two) never ended
/// worse than the earlier search with six; kink-start results count neither way, they are
/// kink-polish results already.
const KINK_MAX_CANDIDATES: usize = 2;

/// Random kink-polish starts for `starts` requested starts and `n` modules: ⌈starts/2⌉, times
/// [`small_kink_factor`]. Some optima lie on kinks whose basins neither the floor starts nor their
/// kink polishes reach: without kink starts 10 of the 38,957 polyhexes of 3–10 modules ended worse
/// (by up to 1.5e-5 relative) than with the four of the sweep before; with ⌈8/2⌉ = 4 none did (1, 2
/// and 3 left 5, 3 and 2 of those 10 worse).
fn kink_starts(starts: u64, n: usize) -> u64 {
    starts.div_ceil(2) * small_kink_factor(n)
}

/// How many times the kink starts run for `n` modules: 4 up to 4 modules, 2 up to 8, then 1.
/// Small formations' kink basins are few and uneven, so which start lands where depends on how the
/// formation is turned: with 4 kink starts a bent 3-module triangle missed its optimum (1924.95)
/// (1938.72 instead, 0.7 % above) for 2 of 40 random rotations and a 4-module T for 1; with 8
/// none did. A kink start costs O(n²) per iteration, so the extra ones cost little where they
/// run, and n ≥ 9 (most of a sweep's time) keeps its 4.
fn small_kink_factor(n: usize) -> u64 {
    match n {
        0..=4 => 4,
        5..=8 => 2,
        _ => 1,
    }
}

/// From this many modules the random kink starts are dropped too when the dual proves its point
/// the best floor point. Unlike the floor starts' rule this one is measured, not proven: a kink
/// start could still find a kink optimum below the floor that the kink polish of the floor
/// candidates misses. On every polyhex of 3–11 modules (182,509, 2026-12-24) dropping them
/// wherever the dual proved its point (60 % of the 11-module shapes) left no objective worse than
/// with them (to 1e-12 relative; ≤ 2.3e-13 either way, the kink polish's own tolerance); with the
/// floor starts' rule the sweep took 98–105 s of CPU against 218 s. Small formations, whose kink optima below the floor are
/// common (pentominoes) and whose kink basins are few and uneven, keep theirs.
const CERTIFIED_KINK_STARTS_FROM: usize = 9;

/// Ulps of f within which a candidate does not displace the point the dual proved the best
/// floor point (f's own rounding, from the SVD of M, is a few ulps).
const CERTIFIED_TIE_ULPS: f64 = 16.0;

/// Smallest formation whose search runs on a thread pool when more than one thread is asked for:
/// below it the tasks take tens of microseconds each, less than starting the pool's threads
/// (the result is the same either way).
pub const POOL_MIN_MODULES: usize = 64;

/// Default seed (the paper's arXiv number).
pub const DEFAULT_SEED: u64 = 2308_03328;

/// Which derivative-free global search (argmin's) runs before the polish, if any.
///
/// The polish's own random starts (floor and kink) run with every choice; the derivative-free
/// searches add their end points as further starts. On all 38,957 polyhexes of 3–10 modules the
/// earlier search with them (and fewer polish starts) never found a better optimum than the
/// default and took 3.8× as long, so the default runs none.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverChoice {
    /// No derivative-free search: the polish's random starts only (default).
    Polish,
    /// Multi-start Nelder-Mead.
    NelderMead,
    /// Particle swarm.
    Pso,
    /// Nelder-Mead and particle swarm (the paper's pair).
    Both,
}

impl SolverChoice {
    /// Name used in reports and on the command line: "polish", "nelder-mead", "pso" or "both".
    pub fn name(self) -> &'static str {
        match self {
            SolverChoice::Polish => "polish",
            SolverChoice::NelderMead => "nelder-mead",
            SolverChoice::Pso => "pso",
            SolverChoice::Both => "both",
        }
    }

    /// Whether Nelder-Mead starts run.
    fn nelder_mead(self) -> bool {
        matches!(self, SolverChoice::NelderMead | SolverChoice::Both)
    }

    /// Whether particle swarms run.
    fn swarm(self) -> bool {
        matches!(self, SolverChoice::Pso | SolverChoice::Both)
    }
}

/// Settings of [`optimize`].
#[derive(Debug, Clone)]
pub struct OptimizeSettings {
    /// Derivative-free search(es) before the polish.
    pub solver: SolverChoice,
    /// Number of random starts: 2× as many floor-polish starts; ⌈starts/2⌉ kink-polish starts; as
    /// many Nelder-Mead starts and ⌈starts/8⌉ swarms when `solver` runs them.
    pub starts: usize,
    /// Seed of every random choice.
    pub seed: u64,
    /// Worker threads (1 = run on the caller's thread; formations under [`POOL_MIN_MODULES`]
    /// modules always do; the result never depends on it).
    pub threads: usize,
    /// Polish on the floor and refine (off gives the raw argmin result).
    pub polish: bool,
}

impl Default for OptimizeSettings {
    fn default() -> Self {
        OptimizeSettings {
            solver: SolverChoice::Polish,
            starts: 8,
            seed: DEFAULT_SEED,
            threads: 1,
            polish: true,
        }
    }
}

/// Where the best heading vector came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Origin {
    /// A Nelder-Mead start (then polished).
    NelderMead,
    /// A particle swarm (then polished).
    Pso,
    /// A random start of the floor polish.
    FloorStart,
    /// A random start of the kink polish.
    KinkStart,
    /// The floor's Lagrangian dual.
    Dual,
    /// Tangential headings θ_i = atan2(r_iy, r_ix) + π/2.
    Tangential,
    /// A box centre of the certificate's branch and bound (then kink-polished).
    BranchAndBound,
}

impl Origin {
    /// Name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            Origin::NelderMead => "nelder-mead",
            Origin::Pso => "pso",
            Origin::FloorStart => "floor-start",
            Origin::KinkStart => "kink-start",
            Origin::Dual => "dual",
            Origin::Tangential => "tangential",
            Origin::BranchAndBound => "branch-and-bound",
        }
    }
}

/// The optimized headings and how they were found.
#[derive(Debug, Clone)]
pub struct Solution {
    /// Optimal headings θ_i in radians, canonical in [0, π).
    pub headings: Vec<f64>,
    /// f and its parts at `headings`, from faer's SVD of M.
    pub evaluation: Evaluation,
    /// Reported objective: the SVD value, never below `lower_bound` (clamped within rounding).
    pub objective: f64,
    /// The certified lower bound f ≥ LB (docs/design.md#the-lower-bound).
    pub lower_bound: f64,
    /// The σ-weight W (m²) of f = cond + W·σ_max² the headings were optimized for.
    pub sigma_weight: f64,
    /// objective − lower_bound (0 certifies global optimality).
    pub gap: f64,
    /// Whether the floor's Lagrangian dual certifies the result optimal among floor points.
    pub dual_certified: bool,
    /// Which start produced the result.
    pub origin: Origin,
    /// Objective evaluations made (all solvers, all starts).
    pub evaluations: u64,
    /// SQP and dual Newton iterations made by the polish.
    pub polish_iterations: u64,
    /// Wall-clock time of the optimization, seconds.
    pub elapsed_s: f64,
    /// The branch-and-bound certificate, when one was asked for ([`certify_solution`]).
    pub certificate: Option<certify::Certificate>,
    /// What the derivative-free searches did.
    pub search: SearchSummary,
}

#[derive(Debug, Clone, Copy)]
enum Task {
    NelderMead(u64),
    Pso(u64),
    FloorStart(u64),
    KinkStart(u64),
    Dual,
    Tangential,
}

#[derive(Debug, Clone)]
struct Candidate {
    /// The unpolished end point and its value (NM/PSO), a start for the kink polish.
    raw: Option<(Vec<f64>, f64)>,
    theta: Vec<f64>,
    value: f64,
    origin: Origin,
    evaluations: u64,
    /// Evaluations of the derivative-free search alone (NM/PSO; 0 for the other tasks).
    search_evaluations: u64,
    polish_iterations: u64,
    /// The floor dual's bound (the dual task only, when its Newton method succeeded).
    dual_bound: Option<f64>,
}

/// Whether the random starts run when the dual has proven its point the best floor point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Starts {
    /// The floor starts are dropped then, and the kink starts too from
    /// [`CERTIFIED_KINK_STARTS_FROM`] modules (the search's rule).
    UnlessCertified,
    /// They always run (tests compare the two).
    #[cfg_attr(not(test), allow(dead_code))]
    Always,
}

/// The search in the modules' given order (see the module docs for the method); callers use
/// [`optimize`], which first puts the modules in a canonical order.
fn search(objective: &Objective, options: &OptimizeSettings) -> Solution {
    search_with(objective, options, Starts::UnlessCertified)
}

/// [`search`] with the start rule given.
fn search_with(objective: &Objective, options: &OptimizeSettings, rule: Starts) -> Solution {
    let start = Instant::now();
    let floor = FloorProblem::new(&objective.positions());
    let budget = Budget::for_modules(objective.len());
    let tasks = plan_tasks(options, &budget, objective.len());
    let pool = if options.threads > 1 && objective.len() >= POOL_MIN_MODULES {
        rayon::ThreadPoolBuilder::new()
            .num_threads(options.threads)
            .build()
            .ok()
    } else {
        None
    };
    let run = |task: &Task| run_task(objective, &floor, options, &budget, *task);
    // The dual (the first task when it runs) goes first. When it proves its point the optimum on
    // the floor ([`proves_floor_optimum`]), a random floor start can only end at a floor point no
    // better than it, to rounding, so the floor starts are dropped; from
    // [`CERTIFIED_KINK_STARTS_FROM`] modules the kink starts are dropped too (a measured rule,
    // see there). Which tasks run depends on the dual's result
    // alone, never on the threads.
    let mut candidates: Vec<Candidate> = Vec::with_capacity(tasks.len());
    let mut rest: &[Task] = &tasks;
    let mut certified = false;
    if let [Task::Dual, others @ ..] = &tasks[..] {
        let dual = run(&Task::Dual);
        certified = rule == Starts::UnlessCertified && proves_floor_optimum(&floor, &dual);
        candidates.push(dual);
        rest = others;
    }
    let drop_kink_starts = certified && objective.len() >= CERTIFIED_KINK_STARTS_FROM;
    let rest: Vec<Task> = rest
        .iter()
        .filter(|t| match t {
            Task::FloorStart(_) => !certified,
            Task::KinkStart(_) => !drop_kink_starts,
            _ => true,
        })
        .copied()
        .collect();
    candidates.extend(par_map(pool.as_ref(), &rest, run));
    let mut search = SearchSummary::of_candidates(
        candidates.iter().map(|c| {
            let raw = c.raw.as_ref().map_or(c.value, |r| r.1);
            (c.origin, c.search_evaluations, raw)
        }),
        budget,
    );
    let mut evaluations: u64 = candidates.iter().map(|c| c.evaluations).sum();
    let polish_iterations: u64 = candidates.iter().map(|c| c.polish_iterations).sum();
    let dual_bound = candidates.iter().find_map(|c| c.dual_bound);
    // Every end point, polished and raw; a stable sort keeps task order among ties.
    let mut points: Vec<(&[f64], f64, Origin)> = Vec::new();
    for c in &candidates {
        points.push((&c.theta, c.value, c.origin));
        if let Some((t, v)) = &c.raw {
            points.push((t, *v, c.origin));
        }
    }
    points.sort_by(|a, b| a.1.total_cmp(&b.1));
    let mut best = (points[0].0.to_vec(), points[0].1, points[0].2);
    // The point the dual proved the best floor point wins ties within the rounding of f: a
    // candidate within that of it is the same optimum reached less exactly (a kink start's end
    // on the floor is ~1e-10 rad off), and only a genuine kink point below the floor beats it.
    let tie = |v: f64| CERTIFIED_TIE_ULPS * f64::EPSILON * v.abs();
    let mut best_certified = false;
    if certified {
        let dual = &candidates[0];
        if dual.value <= best.1 + tie(dual.value) {
            best = (dual.theta.clone(), dual.value, Origin::Dual);
            best_certified = true;
        }
    }
    if options.polish {
        let picked = kink_candidates(objective, &candidates, &points, &budget);
        search.kink_polishes += picked.iter().filter(|p| p.2 != Origin::KinkStart).count() as u64;
        // Kink-start candidates are kink-polish results already: polishing them again
        // reproduces them (to rounding), so they are not polished twice.
        let polished = par_map(pool.as_ref(), &picked, |&(t0, v0, o)| {
            if o == Origin::KinkStart {
                (t0.to_vec(), v0, 0)
            } else {
                refine(objective, t0, v0)
            }
        });
        for ((t, v, evals), p) in polished.into_iter().zip(&picked) {
            evaluations += evals;
            let margin = if best_certified { tie(best.1) } else { 0.0 };
            if v < best.1 - margin {
                best = (t, v, p.2);
                best_certified = false;
            }
        }
    }
    let (mut theta, _, origin) = best;
    for t in theta.iter_mut() {
        *t = canonical(*t);
    }
    let evaluation = objective.evaluate_svd(&theta);
    let lower_bound = objective.lower_bound();
    let objective_value = evaluation.objective.max(lower_bound);
    let u: Vec<f64> = theta.iter().map(|t| 2.0 * t).collect();
    let dual_certified = dual_bound.is_some_and(|b| floor.certified_by(&u, b));
    Solution {
        headings: theta,
        evaluation,
        objective: objective_value,
        lower_bound,
        sigma_weight: objective.sigma_weight(),
        gap: objective_value - lower_bound,
        dual_certified,
        origin,
        evaluations,
        polish_iterations,
        elapsed_s: start.elapsed().as_secs_f64(),
        certificate: None,
        search,
    }
}

/// Whether the dual task's candidate is the optimum of f on the floor, proven by its bound
/// ([`FloorProblem::proves_floor_optimum`]): a random floor start can then do no better.
fn proves_floor_optimum(floor: &FloorProblem, dual: &Candidate) -> bool {
    dual.dual_bound.is_some_and(|b| {
        let u: Vec<f64> = dual.theta.iter().map(|t| 2.0 * t).collect();
        floor.proves_floor_optimum(&u, b)
    })
}

/// The search's tasks for `n` modules in their fixed order (the reduction order of the results).
fn plan_tasks(options: &OptimizeSettings, budget: &Budget, n: usize) -> Vec<Task> {
    let mut tasks = Vec::new();
    if options.polish || options.solver == SolverChoice::Polish {
        tasks.push(Task::Dual);
        tasks.push(Task::Tangential);
    }
    let starts = options.starts.max(1) as u64;
    if options.solver.nelder_mead() {
        tasks.extend((0..starts).map(Task::NelderMead));
    }
    if options.solver.swarm() {
        tasks.extend((0..starts.div_ceil(8)).map(Task::Pso));
    }
    if options.polish {
        tasks.extend((0..FLOOR_STARTS_PER_START * starts).map(Task::FloorStart));
        if budget.kink_starts {
            tasks.extend((0..kink_starts(starts, n)).map(Task::KinkStart));
        }
    }
    tasks
}

/// The candidates the kink polish gets: an optimum can sit on a kink just above the floor, so in
/// full the best distinct polished candidates near the best value (kink-start results are passed
/// through, they are kink-polished already) and every raw Nelder-Mead/PSO end point (each stands
/// for its own basin); in a large formation only the best, when its gap is open ([`Budget`]).
fn kink_candidates<'a>(
    objective: &Objective,
    candidates: &'a [Candidate],
    points: &[(&'a [f64], f64, Origin)],
    budget: &Budget,
) -> Vec<(&'a [f64], f64, Origin)> {
    let best_value = points[0].1;
    if budget.large {
        let gap = best_value - objective.lower_bound();
        let open = gap > LARGE_KINK_GAP * best_value.abs();
        return if open && objective.len() <= KINK_MAX_MODULES {
            vec![points[0]]
        } else {
            Vec::new()
        };
    }
    let mut picked: Vec<(&[f64], f64, Origin)> = Vec::new();
    let mut to_polish = 0;
    for &p in points {
        if to_polish >= KINK_MAX_CANDIDATES || p.1 > best_value + KINK_MARGIN {
            break;
        }
        if !picked.iter().any(|q| (q.1 - p.1).abs() <= 1e-9 * p.1.abs()) {
            to_polish += usize::from(p.2 != Origin::KinkStart);
            picked.push(p);
        }
    }
    for c in candidates {
        if let Some((t, v)) = &c.raw {
            if !picked.iter().any(|q| q.1 == *v) {
                picked.push((t.as_slice(), *v, c.origin));
            }
        }
    }
    picked
}

/// Runs the certificate's branch and bound on `solution` (found for `objective`) and records it.
///
/// When a box centre beats the solution, it is kink-polished and replaces the headings
/// (`found_by` "branch-and-bound"); the certificate then refers to the new objective.
pub fn certify_solution(
    objective: &Objective,
    solution: &mut Solution,
    settings: &certify::CertifySettings,
) {
    let out = certify::certify_from(objective, solution.objective, &solution.headings, settings);
    let mut cert = out.certificate;
    if let Some((theta, value)) = out.better {
        let (mut theta, _, _) = refine(objective, &theta, value);
        for t in theta.iter_mut() {
            *t = canonical(*t);
        }
        let evaluation = objective.evaluate_svd(&theta);
        let value = evaluation.objective.max(solution.lower_bound);
        if value < solution.objective {
            solution.headings = theta;
            solution.evaluation = evaluation;
            solution.objective = value;
            solution.gap = value - solution.lower_bound;
            solution.origin = Origin::BranchAndBound;
            solution.dual_certified = false;
            cert.lower_bound = cert.lower_bound.min(value);
            cert.gap = value - cert.lower_bound;
            cert.status = if cert.lower_bound >= value * (1.0 - cert.tolerance) {
                certify::CertificateStatus::Proven
            } else {
                certify::CertificateStatus::Open
            };
        }
    }
    solution.certificate = Some(cert);
}

/// Maps `f` over `items` on `pool` (or on the caller's thread), results in item order.
fn par_map<T: Sync, R: Send>(
    pool: Option<&rayon::ThreadPool>,
    items: &[T],
    f: impl Fn(&T) -> R + Sync,
) -> Vec<R> {
    match pool {
        Some(pool) => pool.install(|| items.par_iter().map(&f).collect()),
        None => items.iter().map(f).collect(),
    }
}

/// (sin x, cos x): the branch-free polynomial of [`crate::objective::sin_cos`] (a few ulp) where
/// |x| < [`crate::objective::SIN_COS_RANGE`], [`crate::math`]'s otherwise.
#[inline(always)]
pub(crate) fn sin_cos(x: f64) -> (f64, f64) {
    if x.abs() < crate::objective::SIN_COS_RANGE {
        crate::objective::sin_cos(x)
    } else {
        math::sin_cos(x)
    }
}

/// Headings within this distance of 0 or π are written as 0, rad: about 2,000 ulps of π (a
/// polished optimum lands up to ~100 ulps off), far below the optimizer's accuracy.
pub const HEADING_SNAP: f64 = 1e-12;

/// θ reduced to [0, π) (f is π-periodic in every heading), rad, with values within
/// [`HEADING_SNAP`] of 0 or π (179.99999999999824°, 4.4e-16, −0.0) written as +0.0: the one f64
/// that every output (result, YAML, CSV, summary) then writes as it is.
pub fn canonical(theta: f64) -> f64 {
    let t = theta.rem_euclid(PI);
    if t <= HEADING_SNAP || t >= PI - HEADING_SNAP {
        0.0
    } else {
        t
    }
}

/// Seed of start `index` derived from the run seed (SplitMix64 finalizer).
fn start_seed(seed: u64, salt: u64, index: u64) -> u64 {
    let mut z =
        seed ^ salt.wrapping_mul(0xA076_1D64_78BD_642F) ^ index.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

fn random_theta(rng: &mut StdRng, n: usize) -> Vec<f64> {
    (0..n).map(|_| rng.random::<f64>() * PI).collect()
}

fn run_task(
    objective: &Objective,
    floor: &FloorProblem,
    options: &OptimizeSettings,
    budget: &Budget,
    task: Task,
) -> Candidate {
    let n = objective.len();
    let (theta, origin, evaluations) = match task {
        Task::NelderMead(k) => {
            let mut rng = StdRng::seed_from_u64(start_seed(options.seed, 1, k));
            let x0 = random_theta(&mut rng, n);
            let (t, e) = if budget.nelder_mead_block < n {
                let block = random_block(&mut rng, n, budget.nelder_mead_block);
                nelder_mead_block(objective, &x0, &block, 0.5, budget.nelder_mead_iterations)
            } else {
                nelder_mead(objective, &x0, 0.5, budget.nelder_mead_iterations)
            };
            (t, Origin::NelderMead, e)
        }
        Task::Pso(k) => {
            let rng = StdRng::seed_from_u64(start_seed(options.seed, 2, k));
            let (t, e) = pso(
                objective,
                rng,
                budget.swarm_particles,
                budget.swarm_iterations,
            );
            (t, Origin::Pso, e)
        }
        Task::FloorStart(k) => {
            let mut rng = StdRng::seed_from_u64(start_seed(options.seed, 3, k));
            (random_theta(&mut rng, n), Origin::FloorStart, 0)
        }
        Task::Dual => {
            let mut it = 0;
            let dual = floor::dual_solution(floor, &mut it);
            let theta = dual
                .as_ref()
                .map(|d| d.u.iter().map(|u| u / 2.0).collect())
                .unwrap_or_else(|| tangential_headings(&objective.positions()));
            let mut c = polish_candidate(
                objective,
                floor,
                theta,
                Origin::Dual,
                0,
                options.polish,
                budget,
            );
            c.polish_iterations += it;
            c.dual_bound = dual.map(|d| d.bound);
            return c;
        }
        Task::Tangential => (
            tangential_headings(&objective.positions()),
            Origin::Tangential,
            0,
        ),
        Task::KinkStart(k) => {
            let mut rng = StdRng::seed_from_u64(start_seed(options.seed, 4, k));
            let theta = random_theta(&mut rng, n);
            let value = objective.penalized(&theta);
            let (theta, value) = kink::polish(objective, &theta)
                .filter(|p| p.1 < value)
                .unwrap_or((theta, value));
            return Candidate {
                raw: None,
                theta,
                value,
                origin: Origin::KinkStart,
                evaluations: 2,
                search_evaluations: 0,
                polish_iterations: 0,
                dual_bound: None,
            };
        }
    };
    polish_candidate(
        objective,
        floor,
        theta,
        origin,
        evaluations,
        options.polish,
        budget,
    )
}

/// Polishes θ on the floor when that helps; returns the better of the raw and polished points.
fn polish_candidate(
    objective: &Objective,
    floor: &FloorProblem,
    theta: Vec<f64>,
    origin: Origin,
    evaluations: u64,
    polish: bool,
    budget: &Budget,
) -> Candidate {
    let raw_value = objective.penalized(&theta);
    let mut best = Candidate {
        raw: None,
        theta,
        value: raw_value,
        origin,
        evaluations: evaluations + 1,
        search_evaluations: evaluations,
        polish_iterations: 0,
        dual_bound: None,
    };
    if !polish {
        return best;
    }
    let raw_theta = best.theta.clone();
    if let Some((theta, value, iterations)) = floor_polish(objective, floor, &raw_theta, budget) {
        best.polish_iterations += iterations;
        best.evaluations += 1;
        if value <= best.value {
            best.theta = theta;
            best.value = value;
        }
    }
    if matches!(origin, Origin::NelderMead | Origin::Pso) {
        best.raw = Some((raw_theta, raw_value));
    }
    best
}

/// SQP on the floor from θ (then the isotropic point for wide formations); θ, f and iterations.
fn floor_polish(
    objective: &Objective,
    floor: &FloorProblem,
    theta: &[f64],
    budget: &Budget,
) -> Option<(Vec<f64>, f64, u64)> {
    let u0: Vec<f64> = theta.iter().map(|t| 2.0 * t).collect();
    let sqp = Sqp::default();
    let r = sqp.minimize(floor, &u0);
    let mut iterations = r.iterations as u64;
    if r.violation > 1e-9 {
        return None;
    }
    let mut u = r.u;
    if floor.k_of(&u) > floor.isotropic_target() {
        // Wide formation: K can reach n/2, which makes MᵀM isotropic and f = LB. The nearest such
        // point by SQP; where that stalls (it does for hundreds of modules, so large formations
        // skip it), any such point by minimum-norm Newton steps.
        let feas = floor.feasibility(&u);
        let nearest = (!budget.large).then(|| sqp.minimize(&feas, &u));
        iterations += nearest.as_ref().map_or(0, |r| r.iterations as u64);
        match nearest {
            Some(r) if r.violation <= 1e-9 => u = r.u,
            _ => {
                let r =
                    sqp::feasible_point(&feas, &u, FEASIBLE_POINT_ITERATIONS, FEASIBLE_POINT_TOL);
                iterations += r.iterations as u64;
                if r.converged {
                    u = r.u;
                }
            }
        }
    }
    let theta: Vec<f64> = u.iter().map(|u| 0.5 * u).collect();
    let value = objective.penalized(&theta);
    Some((theta, value, iterations))
}

/// One argmin Nelder-Mead run from `x0` with an axis simplex of size `step` radians.
fn nelder_mead(objective: &Objective, x0: &[f64], step: f64, max_iters: u64) -> (Vec<f64>, u64) {
    let counter = AtomicU64::new(0);
    let cost = HeadingCost::new(objective, &counter);
    let best = run_nelder_mead(cost, x0, step, max_iters);
    (best, counter.load(Ordering::Relaxed))
}

/// argmin's Nelder-Mead on `cost` from `x0` with an axis simplex of size `step`; its best point.
fn run_nelder_mead<C>(cost: C, x0: &[f64], step: f64, max_iters: u64) -> Vec<f64>
where
    C: argmin::core::CostFunction<Param = Vec<f64>, Output = f64>,
{
    let mut simplex = vec![x0.to_vec()];
    for i in 0..x0.len() {
        let mut p = x0.to_vec();
        p[i] += step;
        simplex.push(p);
    }
    let solver = match NelderMead::new(simplex).with_sd_tolerance(1e-12) {
        Ok(s) => s,
        Err(_) => return x0.to_vec(),
    };
    // No timer: two clock reads per iteration, and the result never uses them.
    let result = Executor::new(cost, solver)
        .configure(|s| s.max_iters(max_iters))
        .timer(false)
        .run();
    result
        .ok()
        .and_then(|r| r.state().get_best_param().cloned())
        .unwrap_or_else(|| x0.to_vec())
}

/// `k` distinct module indices drawn from `rng` (a partial Fisher-Yates shuffle), ascending.
fn random_block(rng: &mut StdRng, n: usize, k: usize) -> Vec<usize> {
    let mut index: Vec<usize> = (0..n).collect();
    for i in 0..k.min(n) {
        let j = rng.random_range(i..n);
        index.swap(i, j);
    }
    index.truncate(k.min(n));
    index.sort_unstable();
    index
}

/// One argmin Nelder-Mead run that moves only the headings `block` of `x0` (the others stay),
/// with an axis simplex of size `step` radians: O(|block|²) memory instead of O(n²).
fn nelder_mead_block(
    objective: &Objective,
    x0: &[f64],
    block: &[usize],
    step: f64,
    max_iters: u64,
) -> (Vec<f64>, u64) {
    let counter = AtomicU64::new(0);
    let cost = BlockCost::new(objective, x0, block, &counter);
    let y0: Vec<f64> = block.iter().map(|&i| x0[i]).collect();
    let best = run_nelder_mead(cost, &y0, step, max_iters);
    let mut theta = x0.to_vec();
    for (&i, &t) in block.iter().zip(&best) {
        theta[i] = t;
    }
    (theta, counter.load(Ordering::Relaxed))
}

/// One argmin particle-swarm run over [0, π]ⁿ.
fn pso(objective: &Objective, rng: StdRng, particles: usize, iters: u64) -> (Vec<f64>, u64) {
    let n = objective.len();
    let counter = AtomicU64::new(0);
    let cost = HeadingCost::new(objective, &counter);
    let solver = ParticleSwarm::new((vec![0.0; n], vec![PI; n]), particles).with_rng_generator(rng);
    let result = Executor::new(cost, solver)
        .configure(|s| s.max_iters(iters))
        .timer(false)
        .run();
    let best = result
        .ok()
        .and_then(|r| r.state().get_best_param().map(|p| p.position.clone()))
        .unwrap_or_else(|| vec![PI / 2.0; n]);
    (best, counter.load(Ordering::Relaxed))
}

/// Polishes θ onto the nearest optimum on a kink λ₁ = λ₂ (which includes the floor); θ, f, evaluations.
fn refine(objective: &Objective, theta: &[f64], value: f64) -> (Vec<f64>, f64, u64) {
    match kink::polish(objective, theta) {
        Some((t, v)) if v < value => (t, v, 1),
        _ => (theta.to_vec(), value, 1),
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn canonical_headings_snap_near_0_and_pi_and_stay_in_range() {
        // 179.99999999999824° (a result of the chevron), 4.4e-16 (the rectangle's m1), π, −π
        // and −0.0 are all +0.0.
        for t in [
            PI - 3.07e-14,
            4.440892098500626e-16,
            1.4210854715202004e-14,
            PI,
            -PI,
            -0.0,
        ] {
            assert_eq!(super::canonical(t).to_bits(), 0, "{t:e}");
        }
        for t in [0.3, 1.0, 2.9, -0.7, 12.0, PI - 1e-9, 1e-9] {
            let c = super::canonical(t);
            assert!((0.0..PI).contains(&c), "{t} -> {c}");
            assert_eq!(
                super::canonical(c).to_bits(),
                c.to_bits(),
                "idempotent at {t}"
            );
            let d = (c - t).rem_euclid(PI);
            assert!(d.min(PI - d) < 1e-12, "{t} -> {c}");
        }
    }

    use super::*;
    use crate::formation::families;

    fn solve(f: &crate::Formation) -> Solution {
        optimize(
            &Objective::new(&f.positions(), f.wheel_radius),
            &OptimizeSettings::default(),
        )
    }

    #[test]
    fn starts_are_dropped_exactly_when_the_dual_proves_the_best_floor_point() {
        // Every polyhex of 4–6 modules and every 40th of 9 and 10: where the dual proves its point
        // the floor starts (and from 9 modules the kink starts) are dropped and the optimum stays
        // (to rounding for the floor starts' rule, a proof; within 1e-12 for the kink starts', a
        // measured rule); where it proves nothing the search is the one with every start, bit for
        // bit.
        use crate::sweep::enumerate::{centers, free_shapes, Lattice};
        let options = OptimizeSettings::default();
        let mut dropped = [0; 2];
        let mut kept = 0;
        for n in [4, 5, 6, 9, 10] {
            let shapes = free_shapes(Lattice::Triangular, n);
            let every = if n < 9 { 1 } else { 40 };
            for cells in shapes.iter().step_by(every) {
                let pos = centers(Lattice::Triangular, cells, 0.1);
                let f = crate::Formation::from_centers("p", &pos).unwrap();
                let obj = Objective::new(&f.positions(), f.wheel_radius);
                let floor = FloorProblem::new(&obj.positions());
                let budget = Budget::for_modules(n);
                let dual = run_task(&obj, &floor, &options, &budget, Task::Dual);
                let certified = proves_floor_optimum(&floor, &dual);
                let rule = search_with(&obj, &options, Starts::UnlessCertified);
                let all = search_with(&obj, &options, Starts::Always);
                if certified {
                    let large = n >= CERTIFIED_KINK_STARTS_FROM;
                    dropped[large as usize] += 1;
                    // 16 floor starts fewer (one polish each at least), and 4 kink starts (2 each).
                    let fewer = 16 + if large { 8 } else { 0 };
                    assert!(rule.evaluations + fewer <= all.evaluations, "{cells:?}");
                    let tol = if large { 1e-12 } else { 1e-13 };
                    assert!(
                        rule.objective <= all.objective * (1.0 + tol),
                        "{cells:?}: {} > {}",
                        rule.objective,
                        all.objective
                    );
                } else {
                    kept += 1;
                    assert_eq!(rule.evaluations, all.evaluations, "{cells:?}");
                    assert_eq!(rule.objective.to_bits(), all.objective.to_bits());
                    let bits = |s: &Solution| s.headings.iter().map(|t| t.to_bits()).collect();
                    let (a, b): (Vec<u64>, Vec<u64>) = (bits(&rule), bits(&all));
                    assert_eq!(a, b, "{cells:?}");
                }
            }
        }
        assert!(
            dropped[0] > 20 && dropped[1] > 20 && kept > 5,
            "dropped {dropped:?}, kept {kept}"
        );
        // A wide ring: its max-K point is certified but K > n/2, so every start still runs (the
        // floor starts reach the isotropic point, f = LB).
        let f = families::ring(50).unwrap();
        let obj = Objective::new(&f.positions(), f.wheel_radius);
        let rule = search_with(&obj, &options, Starts::UnlessCertified);
        let all = search_with(&obj, &options, Starts::Always);
        assert_eq!(rule.evaluations, all.evaluations);
        assert!(rule.gap.abs() < 1e-9, "gap {}", rule.gap);
    }

    /// (Nelder-Mead, swarm, floor-start, kink-start) task counts of a plan.
    fn task_counts(tasks: &[Task]) -> [usize; 4] {
        let mut k = [0; 4];
        for t in tasks {
            match t {
                Task::NelderMead(_) => k[0] += 1,
                Task::Pso(_) => k[1] += 1,
                Task::FloorStart(_) => k[2] += 1,
                Task::KinkStart(_) => k[3] += 1,
                Task::Dual | Task::Tangential => {}
            }
        }
        k
    }

    #[test]
    fn the_default_plan_runs_the_polish_starts_and_kink_starts_below_the_large_size() {
        let options = OptimizeSettings::default();
        assert_eq!(options.solver, SolverChoice::Polish);
        let small = plan_tasks(&options, &Budget::for_modules(11), 11);
        assert!(matches!(small[..2], [Task::Dual, Task::Tangential]));
        assert_eq!(task_counts(&small), [0, 0, 16, 4]);
        // Smaller formations run more kink starts: twice as many up to 8 modules, 4× up to 4.
        for (n, kink) in [(9, 4), (8, 8), (5, 8), (4, 16), (3, 16)] {
            let tasks = plan_tasks(&options, &Budget::for_modules(n), n);
            assert_eq!(task_counts(&tasks), [0, 0, 16, kink], "{n} modules");
        }
        let n = LARGE_FORMATION + 1;
        let large = plan_tasks(&options, &Budget::for_modules(n), n);
        assert_eq!(task_counts(&large), [0, 0, 16, 0]);
        let both = OptimizeSettings {
            solver: SolverChoice::Both,
            starts: 9,
            ..OptimizeSettings::default()
        };
        assert_eq!(
            task_counts(&plan_tasks(&both, &Budget::for_modules(4), 4)),
            [9, 2, 18, 20]
        );
        let pso = OptimizeSettings {
            solver: SolverChoice::Pso,
            ..both.clone()
        };
        assert_eq!(
            task_counts(&plan_tasks(&pso, &Budget::for_modules(12), 12)),
            [0, 2, 18, 5]
        );
        // Without the polish only the derivative-free searches run (the dual's and the
        // tangential headings, unpolished, when there are none).
        let raw = OptimizeSettings {
            polish: false,
            ..OptimizeSettings::default()
        };
        let tasks = plan_tasks(&raw, &Budget::for_modules(6), 6);
        assert_eq!(task_counts(&tasks), [0, 0, 0, 0]);
        assert!(!tasks.is_empty());
        for name in ["polish", "nelder-mead", "pso", "both"] {
            let choice = [
                SolverChoice::Polish,
                SolverChoice::NelderMead,
                SolverChoice::Pso,
                SolverChoice::Both,
            ]
            .into_iter()
            .find(|c| c.name() == name);
            assert!(choice.is_some(), "{name}");
        }
    }

    #[test]
    fn the_kink_polish_gets_the_two_best_distinct_floor_candidates_and_passes_kink_starts() {
        let f = families::grid(2, 3).unwrap();
        let obj = Objective::new(&f.positions(), f.wheel_radius);
        let t = [0.0; 6];
        let p = |v: f64, o: Origin| (&t[..], v, o);
        let points = [
            p(10.0, Origin::KinkStart),
            p(10.0 + 1e-12, Origin::FloorStart), // the same value: not distinct
            p(10.5, Origin::KinkStart),
            p(10.6, Origin::FloorStart),
            p(10.7, Origin::Dual),
            p(10.8, Origin::FloorStart), // a third floor candidate: over the limit
        ];
        let picked = kink_candidates(&obj, &[], &points, &Budget::for_modules(6));
        let values: Vec<f64> = picked.iter().map(|q| q.1).collect();
        assert_eq!(values, [10.0, 10.5, 10.6, 10.7]);
        // Candidates beyond the margin are never picked.
        let far = [
            p(10.0, Origin::FloorStart),
            p(10.0 + 2.5, Origin::FloorStart),
        ];
        let picked = kink_candidates(&obj, &[], &far, &Budget::for_modules(6));
        assert_eq!(picked.len(), 1);
    }

    #[test]
    fn rings_reach_the_lower_bound() {
        for n in [3, 6, 12] {
            let s = solve(&families::ring(n).unwrap());
            assert!(s.gap < 1e-9, "ring {n}: gap {}", s.gap);
        }
    }

    #[test]
    fn rectangle_has_the_known_gap() {
        let s = solve(&families::grid(2, 3).unwrap());
        assert!((s.gap - 0.012).abs() < 0.001, "gap {}", s.gap);
        assert!(s.headings.iter().all(|&t| (0.0..PI).contains(&t)));
    }

    #[test]
    fn the_dual_certifies_only_a_max_k_floor_point() {
        // The rectangle's optimum is the best floor point (gap 0.012 > 0): certified by the dual.
        let rect = solve(&families::grid(2, 3).unwrap());
        assert!(rect.dual_certified && rect.gap > 1e-3);
        // The triangle is wide: its optimum is an isotropic point, not the max-K point.
        let tri = solve(&families::ring(3).unwrap());
        assert!(!tri.dual_certified && tri.gap < 1e-9);
        // Moving one heading of the rectangle's optimum off the floor loses the certificate.
        let f = families::grid(2, 3).unwrap();
        let floor = FloorProblem::new(&f.positions());
        let dual = floor::dual_solution(&floor, &mut 0).unwrap();
        let mut u: Vec<f64> = rect.headings.iter().map(|t| 2.0 * t).collect();
        assert!(floor.certified_by(&u, dual.bound));
        u[2] += 1e-3;
        assert!(!floor.certified_by(&u, dual.bound));
    }

    #[test]
    fn the_dual_bound_is_below_every_floor_point_found() {
        // Weak duality: every floor point the SQP reaches from random starts has φ ≥ bound.
        let pentomino = [[0.0, 0.0], [0.1, 0.0], [0.2, 0.0], [0.2, 0.1], [0.0, -0.1]];
        let shapes = [
            families::grid(2, 3),
            families::grid(2, 5),
            crate::Formation::from_centers("s", &pentomino),
        ];
        for f in shapes.map(Result::unwrap) {
            let floor = FloorProblem::new(&f.positions());
            let bound = floor::dual_solution(&floor, &mut 0).expect(&f.name).bound;
            let mut rng = StdRng::seed_from_u64(5);
            let mut reached = 0;
            for _ in 0..20 {
                let u0: Vec<f64> = (0..f.len())
                    .map(|_| rng.random::<f64>() * 2.0 * PI)
                    .collect();
                let r = Sqp::default().minimize(&floor, &u0);
                if r.violation < 1e-10 {
                    reached += 1;
                    assert!(r.phi >= bound, "{} < {bound}", r.phi);
                }
            }
            assert!(reached >= 5, "{reached} of 20 starts reached the floor");
        }
    }

    #[test]
    fn same_seed_same_result_any_thread_count() {
        // Large enough for the search to run on a pool when two threads are asked for.
        let f = families::compact_disc(POOL_MIN_MODULES).unwrap();
        let obj = Objective::new(&f.positions(), f.wheel_radius);
        let a = optimize(
            &obj,
            &OptimizeSettings {
                threads: 1,
                ..OptimizeSettings::default()
            },
        );
        let b = optimize(
            &obj,
            &OptimizeSettings {
                threads: 2,
                ..OptimizeSettings::default()
            },
        );
        assert_eq!(a.headings, b.headings);
        assert_eq!(a.evaluations, b.evaluations);
    }
}
