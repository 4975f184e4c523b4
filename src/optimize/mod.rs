//! Heading optimization: multi-start Nelder-Mead and particle swarm (argmin), structured polish.
//!
//! The search minimizes f(θ) = cond(M) + σ_max(M)² over θ ∈ [0, π)ⁿ (f is π-periodic in each θ_i).
//! f has a kink at its optimum (the top two eigenvalues of MᵀM meet on the floor n/(2R²)), where
//! derivative-free solvers stall. So every start is polished on the floor
//! ([`floor::FloorProblem`], a smooth problem solved by [`sqp::Sqp`] to machine precision), the
//! floor's Lagrangian dual supplies a global candidate, and a final Nelder-Mead refinement with
//! shrinking simplices catches the rare optimum off the floor.
//!
//! Determinism: every start draws from its own RNG seeded by (seed, start index), results are
//! reduced in start order, so the outcome is bit-identical for any thread count.

pub mod floor;
pub mod kink;
pub mod problem;
pub mod sqp;

use std::f64::consts::PI;
use std::time::Instant;

use argmin::core::{Executor, State};
use argmin::solver::neldermead::NelderMead;
use argmin::solver::particleswarm::ParticleSwarm;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use crate::objective::{Evaluation, Objective};
use floor::FloorProblem;
use problem::HeadingCost;
use sqp::Sqp;
use std::sync::atomic::{AtomicU64, Ordering};

/// Random floor-polish starts per requested start (they are cheap: O(n) per SQP iteration).
const FLOOR_STARTS_PER_START: u64 = 8;

/// Formations up to this size get the kink polish on every start (it costs O(n²) per iteration).
const KINK_PER_START_MAX_N: usize = 16;

/// Distinct local optima refined off the floor after the polish: small formations have many
/// optima just off the floor, large ones are cheap to certify on it.
fn refined_candidates(n: usize) -> usize {
    if n <= 8 {
        6
    } else {
        3
    }
}

/// Default seed (the paper's arXiv number).
pub const DEFAULT_SEED: u64 = 2308_03328;

/// Which derivative-free global search runs before the polish.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolverChoice {
    /// Multi-start Nelder-Mead only.
    NelderMead,
    /// Particle swarm only.
    Pso,
    /// Both (default).
    Both,
}

impl SolverChoice {
    /// Name used in reports: "nelder-mead", "pso" or "both".
    pub fn name(self) -> &'static str {
        match self {
            SolverChoice::NelderMead => "nelder-mead",
            SolverChoice::Pso => "pso",
            SolverChoice::Both => "both",
        }
    }
}

/// Settings of [`optimize`].
#[derive(Debug, Clone)]
pub struct Options {
    /// Global search solver(s).
    pub solver: SolverChoice,
    /// Number of random starts: Nelder-Mead starts; 8× as many floor-polish starts; ⌈starts/8⌉ swarms.
    pub starts: usize,
    /// Seed of every random choice.
    pub seed: u64,
    /// Worker threads (1 = run on the caller's thread; the result never depends on it).
    pub threads: usize,
    /// Polish on the floor and refine (off gives the raw argmin result).
    pub polish: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            solver: SolverChoice::Both,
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
    /// The floor's Lagrangian dual.
    Dual,
    /// Tangential headings θ_i = atan2(r_iy, r_ix) + π/2.
    Tangential,
}

impl Origin {
    /// Name used in reports.
    pub fn name(self) -> &'static str {
        match self {
            Origin::NelderMead => "nelder-mead",
            Origin::Pso => "pso",
            Origin::FloorStart => "floor-start",
            Origin::Dual => "dual",
            Origin::Tangential => "tangential",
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
    /// The certified lower bound of DESIGN.md §4.
    pub lower_bound: f64,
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
}

#[derive(Debug, Clone, Copy)]
enum Task {
    NelderMead(u64),
    Pso(u64),
    FloorStart(u64),
    Dual,
    Tangential,
}

#[derive(Debug, Clone)]
struct Candidate {
    /// The unpolished end point and its value (NM/PSO), a seed for the off-floor refinement.
    raw: Option<(Vec<f64>, f64)>,
    theta: Vec<f64>,
    value: f64,
    origin: Origin,
    evaluations: u64,
    polish_iterations: u64,
    dual_feasible: bool,
}

/// Finds optimal wheel headings for `objective` (see the module docs for the method).
pub fn optimize(objective: &Objective, options: &Options) -> Solution {
    let start = Instant::now();
    let n = objective.len();
    let floor = FloorProblem::new(&objective.positions());
    let mut tasks = Vec::new();
    if options.polish {
        tasks.push(Task::Dual);
        tasks.push(Task::Tangential);
    }
    let starts = options.starts.max(1) as u64;
    if options.solver != SolverChoice::Pso {
        tasks.extend((0..starts).map(Task::NelderMead));
    }
    if options.solver != SolverChoice::NelderMead {
        tasks.extend((0..starts.div_ceil(8)).map(Task::Pso));
    }
    if options.polish {
        tasks.extend((0..FLOOR_STARTS_PER_START * starts).map(Task::FloorStart));
    }
    let run = |task: &Task| run_task(objective, &floor, options, *task);
    let candidates: Vec<Candidate> = if options.threads <= 1 {
        tasks.iter().map(run).collect()
    } else {
        match rayon::ThreadPoolBuilder::new()
            .num_threads(options.threads)
            .build()
        {
            Ok(pool) => pool.install(|| tasks.par_iter().map(run).collect()),
            Err(_) => tasks.iter().map(run).collect(),
        }
    };
    let mut evaluations: u64 = candidates.iter().map(|c| c.evaluations).sum();
    let polish_iterations: u64 = candidates.iter().map(|c| c.polish_iterations).sum();
    let best = candidates
        .iter()
        .enumerate()
        .min_by(|(i, a), (j, b)| a.value.total_cmp(&b.value).then(i.cmp(j)))
        .map(|(_, c)| c.clone())
        .expect("at least one task");
    let dual_value = candidates
        .iter()
        .find(|c| c.origin == Origin::Dual && c.dual_feasible)
        .map(|c| c.value);
    let mut theta = best.theta.clone();
    let mut best_value = best.value;
    let mut origin = best.origin;
    if options.polish {
        // Refine the few best distinct local optima: the true optimum can sit just off the floor.
        let mut points: Vec<(&[f64], f64, Origin)> = Vec::new();
        for c in &candidates {
            points.push((&c.theta, c.value, c.origin));
            if let Some((t, v)) = &c.raw {
                points.push((t, *v, c.origin));
            }
        }
        // Stable sort: ties keep task order, so the choice is deterministic.
        points.sort_by(|a, b| a.1.total_cmp(&b.1));
        let mut picked: Vec<f64> = Vec::new();
        for &(t0, v0, o) in &points {
            if picked.len() >= refined_candidates(n) {
                break;
            }
            if picked.iter().any(|&v| (v - v0).abs() <= 1e-9 * v.abs()) {
                continue;
            }
            picked.push(v0);
            let (t, v, evals) = refine(objective, t0, v0);
            evaluations += evals;
            if v < best_value {
                theta = t;
                best_value = v;
                origin = o;
            }
        }
    }
    for t in theta.iter_mut() {
        *t = canonical(*t);
    }
    let evaluation = objective.evaluate_svd(&theta);
    let lower_bound = objective.lower_bound();
    let objective_value = evaluation.objective.max(lower_bound);
    let dual_certified =
        dual_value.is_some_and(|v| (v - evaluation.objective).abs() <= 1e-9 * v.abs().max(1.0));
    Solution {
        headings: theta,
        evaluation,
        objective: objective_value,
        lower_bound,
        gap: objective_value - lower_bound,
        dual_certified,
        origin,
        evaluations,
        polish_iterations,
        elapsed_s: start.elapsed().as_secs_f64(),
    }
}

/// θ reduced to [0, π) (f is π-periodic in every heading).
pub fn canonical(theta: f64) -> f64 {
    let t = theta.rem_euclid(PI);
    if t >= PI {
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
    options: &Options,
    task: Task,
) -> Candidate {
    let n = objective.len();
    let (theta, origin, evaluations) = match task {
        Task::NelderMead(k) => {
            let mut rng = StdRng::seed_from_u64(start_seed(options.seed, 1, k));
            let x0 = random_theta(&mut rng, n);
            let (t, e) = nelder_mead(objective, &x0, 0.5, 30 * n as u64 + 60);
            (t, Origin::NelderMead, e)
        }
        Task::Pso(k) => {
            let rng = StdRng::seed_from_u64(start_seed(options.seed, 2, k));
            let (t, e) = pso(objective, rng, 20 + n, 60);
            (t, Origin::Pso, e)
        }
        Task::FloorStart(k) => {
            let mut rng = StdRng::seed_from_u64(start_seed(options.seed, 3, k));
            (random_theta(&mut rng, n), Origin::FloorStart, 0)
        }
        Task::Dual => {
            let mut it = 0;
            let u = floor::dual_candidate(floor, &mut it);
            let theta = u
                .map(|u| u.iter().map(|u| u / 2.0).collect())
                .unwrap_or_else(|| tangential(objective));
            let mut c = polish_candidate(objective, floor, theta, Origin::Dual, 0, options.polish);
            c.polish_iterations += it;
            return c;
        }
        Task::Tangential => (tangential(objective), Origin::Tangential, 0),
    };
    polish_candidate(objective, floor, theta, origin, evaluations, options.polish)
}

/// Polishes θ on the floor when that helps; returns the better of the raw and polished points.
fn polish_candidate(
    objective: &Objective,
    floor: &FloorProblem,
    theta: Vec<f64>,
    origin: Origin,
    evaluations: u64,
    polish: bool,
) -> Candidate {
    let raw_value = objective.penalized(&theta);
    let mut best = Candidate {
        raw: None,
        theta,
        value: raw_value,
        origin,
        evaluations: evaluations + 1,
        polish_iterations: 0,
        dual_feasible: false,
    };
    if !polish {
        return best;
    }
    let raw_theta = best.theta.clone();
    if let Some((theta, value, iterations)) = floor_polish(objective, floor, &raw_theta) {
        best.polish_iterations += iterations;
        best.evaluations += 1;
        best.dual_feasible = origin == Origin::Dual;
        if value <= best.value {
            best.theta = theta;
            best.value = value;
            if matches!(origin, Origin::NelderMead | Origin::Pso) {
                best.raw = Some((raw_theta.clone(), raw_value));
            }
        }
    }
    if objective.len() <= KINK_PER_START_MAX_N {
        // Small formations often have their optimum on a kink above the floor: polish every start.
        let floor_point = best.theta.clone();
        for start in [&raw_theta, &floor_point] {
            if let Some((t, v)) = kink::polish(objective, start) {
                best.evaluations += 1;
                if v < best.value {
                    best.theta = t;
                    best.value = v;
                }
            }
        }
    }
    best
}

/// SQP on the floor from θ (then the isotropic point for wide formations); θ, f and iterations.
fn floor_polish(
    objective: &Objective,
    floor: &FloorProblem,
    theta: &[f64],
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
        // Wide formation: K can reach n/2, which makes MᵀM isotropic and f = LB.
        let feas = floor.feasibility(&u);
        let r2 = sqp.minimize(&feas, &u);
        iterations += r2.iterations as u64;
        if r2.violation <= 1e-9 {
            u = r2.u;
        }
    }
    let theta: Vec<f64> = u.iter().map(|u| 0.5 * u).collect();
    let value = objective.penalized(&theta);
    Some((theta, value, iterations))
}

/// Tangential headings θ_i = atan2(r_iy, r_ix) + π/2 (0 for a module on the origin).
pub fn tangential(objective: &Objective) -> Vec<f64> {
    objective
        .positions()
        .iter()
        .map(|p| {
            if p[0] == 0.0 && p[1] == 0.0 {
                0.0
            } else {
                p[1].atan2(p[0]) + PI / 2.0
            }
        })
        .collect()
}

/// One argmin Nelder-Mead run from `x0` with an axis simplex of size `step` radians.
fn nelder_mead(objective: &Objective, x0: &[f64], step: f64, max_iters: u64) -> (Vec<f64>, u64) {
    let counter = AtomicU64::new(0);
    let cost = HeadingCost::new(objective, &counter);
    let mut simplex = vec![x0.to_vec()];
    for i in 0..x0.len() {
        let mut p = x0.to_vec();
        p[i] += step;
        simplex.push(p);
    }
    let solver = match NelderMead::new(simplex).with_sd_tolerance(1e-12) {
        Ok(s) => s,
        Err(_) => return (x0.to_vec(), 0),
    };
    let result = Executor::new(cost, solver)
        .configure(|s| s.max_iters(max_iters))
        .run();
    let best = result
        .ok()
        .and_then(|r| r.state().get_best_param().cloned())
        .unwrap_or_else(|| x0.to_vec());
    (best, counter.load(Ordering::Relaxed))
}

/// One argmin particle-swarm run over [0, π]ⁿ.
fn pso(objective: &Objective, rng: StdRng, particles: usize, iters: u64) -> (Vec<f64>, u64) {
    let n = objective.len();
    let counter = AtomicU64::new(0);
    let cost = HeadingCost::new(objective, &counter);
    let solver = ParticleSwarm::new((vec![0.0; n], vec![PI; n]), particles).with_rng_generator(rng);
    let result = Executor::new(cost, solver)
        .configure(|s| s.max_iters(iters))
        .run();
    let best = result
        .ok()
        .and_then(|r| r.state().get_best_param().map(|p| p.position.clone()))
        .unwrap_or_else(|| vec![PI / 2.0; n]);
    (best, counter.load(Ordering::Relaxed))
}

/// Nelder-Mead restarts around θ with shrinking simplices; returns the best point, value, evaluations.
fn refine(objective: &Objective, theta: &[f64], value: f64) -> (Vec<f64>, f64, u64) {
    let n = objective.len() as u64;
    let mut best = theta.to_vec();
    let mut best_value = value;
    let mut evaluations = 0;
    let mut step = 1e-2;
    let mut rounds = 0;
    while step > 1e-7 && rounds < 12 {
        rounds += 1;
        let (t, e) = nelder_mead(objective, &best, step, 20 * n + 50);
        evaluations += e;
        let v = objective.penalized(&t);
        evaluations += 1;
        if v < best_value - 1e-12 * best_value.abs() {
            best = t;
            best_value = v;
        } else {
            step *= 0.1;
        }
    }
    let (mut best, mut best_value, e) = bfgs(objective, &best, best_value);
    evaluations += e;
    // The optimum may sit on a kink above the floor (λ₁ = λ₂): polish onto it from both ends.
    for start in [theta, &best.clone()] {
        if let Some((t, v)) = kink::polish(objective, start) {
            evaluations += 1;
            if v < best_value {
                best = t;
                best_value = v;
            }
        }
    }
    (best, best_value, evaluations)
}

/// BFGS on f with the analytic gradient (DESIGN.md §4) and an Armijo line search.
///
/// Off the floor the top singular value is simple and f is smooth, so this converges fast to the
/// optimum that the derivative-free solvers only approach. Stops where the gradient is undefined.
fn bfgs(objective: &Objective, theta: &[f64], value: f64) -> (Vec<f64>, f64, u64) {
    let n = theta.len();
    let mut x = theta.to_vec();
    let mut fx = value;
    let mut evaluations = 0;
    if objective.gradient(&x).is_none() {
        // On the floor the top singular value is double: step off it (deterministically) first.
        for (i, t) in x.iter_mut().enumerate() {
            *t += 1e-5
                * (0.618_033_988_749_895 * (i + 1) as f64)
                    .fract()
                    .mul_add(2.0, -1.0);
        }
        fx = objective.penalized(&x);
        evaluations += 1;
    }
    let Some(mut g) = objective.gradient(&x) else {
        return (theta.to_vec(), value, evaluations);
    };
    let gscale = g.iter().fold(0.0f64, |a, v| a.max(v.abs())).max(1.0);
    let mut h = vec![vec![0.0; n]; n];
    for (i, row) in h.iter_mut().enumerate() {
        row[i] = 1e-2 / gscale;
    }
    let mut trial = vec![0.0; n];
    for _ in 0..200 {
        let d: Vec<f64> = (0..n)
            .map(|i| -(0..n).map(|j| h[i][j] * g[j]).sum::<f64>())
            .collect();
        let slope: f64 = d.iter().zip(&g).map(|(a, b)| a * b).sum();
        if slope >= 0.0 || slope.abs() < 1e-18 {
            break;
        }
        let mut t = 1.0;
        let mut accepted = None;
        while t > 1e-12 {
            for i in 0..n {
                trial[i] = x[i] + t * d[i];
            }
            let ft = objective.penalized(&trial);
            evaluations += 1;
            if ft <= fx + 1e-4 * t * slope {
                accepted = Some(ft);
                break;
            }
            t *= 0.5;
        }
        let Some(ft) = accepted else { break };
        let Some(gt) = objective.gradient(&trial) else {
            if ft < fx {
                x.copy_from_slice(&trial);
                fx = ft;
            }
            break;
        };
        let sv: Vec<f64> = (0..n).map(|i| trial[i] - x[i]).collect();
        let yv: Vec<f64> = (0..n).map(|i| gt[i] - g[i]).collect();
        let sy: f64 = sv.iter().zip(&yv).map(|(a, b)| a * b).sum();
        let improvement = fx - ft;
        x.copy_from_slice(&trial);
        fx = ft;
        g = gt;
        if sy > 1e-300 {
            // H ← (I − ρ s yᵀ) H (I − ρ y sᵀ) + ρ s sᵀ
            let rho = 1.0 / sy;
            let hy: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|j| h[i][j] * yv[j]).sum())
                .collect();
            let yhy: f64 = yv.iter().zip(&hy).map(|(a, b)| a * b).sum();
            for i in 0..n {
                for j in 0..n {
                    h[i][j] += -rho * (hy[i] * sv[j] + sv[i] * hy[j])
                        + (rho * rho * yhy + rho) * sv[i] * sv[j];
                }
            }
        }
        if improvement <= 1e-13 * fx.abs() {
            break;
        }
    }
    if fx < value {
        (x, fx, evaluations)
    } else {
        (theta.to_vec(), value, evaluations)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::families;

    fn solve(f: &crate::Formation) -> Solution {
        optimize(
            &Objective::new(&f.positions(), f.wheel_radius),
            &Options::default(),
        )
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
    fn same_seed_same_result_any_thread_count() {
        let f = families::hexdisc(1).unwrap();
        let obj = Objective::new(&f.positions(), f.wheel_radius);
        let a = optimize(
            &obj,
            &Options {
                threads: 1,
                ..Options::default()
            },
        );
        let b = optimize(
            &obj,
            &Options {
                threads: 2,
                ..Options::default()
            },
        );
        assert_eq!(a.headings, b.headings);
        assert_eq!(a.evaluations, b.evaluations);
    }
}
