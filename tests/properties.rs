//! Property tests of the heading objective and optimizer (docs/design.md#symmetries and
//! docs/design.md#the-lower-bound), of the structure simulation's energy bound (g) and of the
//! reference trajectories' derivatives (h).
//!
//! Formations are random connected lattice animals of 3..=12 modules, grown cell by cell on the
//! triangular lattice (axial coordinates, 6 neighbours) or the square grid (4 neighbours), with
//! docked neighbours d = 0.1 m apart. Growth either adds a uniformly chosen frontier cell (compact
//! blobs) or extends from the last added cell (snakes and lines), so both kinds are covered.
//!
//! Objective-level properties compare f to 1e-9 relative; optimizer-level ones compare optima to
//! 1e-6 absolute on f (f is > 99 % σ_max², so optimizer accuracy is judged in absolute terms;
//! docs/design.md#the-objective).
//!
//! Failing inputs are not written to a `proptest-regressions` file (`failure_persistence: None`);
//! proptest prints the shrunk input (lattice cells, centers, headings) with the failure message.

use std::f64::consts::PI;

use omniform::formation::families::axial_to_xy;
use omniform::objective::Method;
use omniform::optimize::{optimize, OptimizeSettings, Solution};
use omniform::{Formation, Objective};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngSeed};

/// Docked center-to-center distance of the default module, metres.
const D: f64 = 0.1;

const TRIANGULAR: [(i64, i64); 6] = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, -1), (-1, 1)];
const SQUARE: [(i64, i64); 4] = [(1, 0), (-1, 0), (0, 1), (0, -1)];

/// A random lattice animal: its lattice, integer cells in growth order, and module centers (m).
#[derive(Clone)]
struct Shape {
    triangular: bool,
    cells: Vec<(i64, i64)>,
    centers: Vec<[f64; 2]>,
}

/// One line per field, so a shrunk failing case is easy to paste into a formation file.
impl std::fmt::Debug for Shape {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let lattice = if self.triangular {
            "triangular"
        } else {
            "square"
        };
        write!(
            f,
            "Shape {{ lattice: {lattice}, cells: {:?}, centers: {:?} }}",
            self.cells, self.centers
        )
    }
}

impl Shape {
    fn len(&self) -> usize {
        self.centers.len()
    }

    /// The validated formation; a valid lattice animal must always pass validation.
    fn formation(&self) -> Formation {
        Formation::from_centers("prop", &self.centers).unwrap_or_else(|e| {
            panic!(
                "from_centers rejected a connected lattice animal {:?}: {e}",
                self.centers
            )
        })
    }

    fn objective(&self) -> Objective {
        let f = self.formation();
        Objective::new(&f.positions(), f.wheel_radius)
    }
}

/// Grows an n-cell animal from the origin; `choices[k]` picks cell k (its top bit chooses
/// between "any frontier cell" and "a free neighbour of the last cell").
fn grow(triangular: bool, n: usize, choices: &[u32]) -> Shape {
    let nbrs: &[(i64, i64)] = if triangular { &TRIANGULAR } else { &SQUARE };
    let mut cells: Vec<(i64, i64)> = vec![(0, 0)];
    for k in 1..n {
        let c = choices[k % choices.len()];
        let free_of = |cell: (i64, i64), cells: &[(i64, i64)], out: &mut Vec<(i64, i64)>| {
            for &(dq, dr) in nbrs {
                let p = (cell.0 + dq, cell.1 + dr);
                if !cells.contains(&p) && !out.contains(&p) {
                    out.push(p);
                }
            }
        };
        let mut candidates = Vec::new();
        if c & 0x8000_0000 != 0 {
            free_of(*cells.last().expect("non-empty"), &cells, &mut candidates);
        }
        if candidates.is_empty() {
            for &cell in &cells {
                free_of(cell, &cells, &mut candidates);
            }
        }
        let pick = candidates[(c & 0x7fff_ffff) as usize % candidates.len()];
        cells.push(pick);
    }
    let centers = cells
        .iter()
        .map(|&(a, b)| {
            if triangular {
                axial_to_xy(a, b)
            } else {
                [D * a as f64, D * b as f64]
            }
        })
        .collect();
    Shape {
        triangular,
        cells,
        centers,
    }
}

fn shape() -> impl Strategy<Value = Shape> {
    (
        any::<bool>(),
        3usize..=12,
        prop::collection::vec(any::<u32>(), 12),
    )
        .prop_map(|(t, n, c)| grow(t, n, &c))
}

/// A shape with n random headings in (−2π, 2π).
fn shape_and_headings() -> impl Strategy<Value = (Shape, Vec<f64>)> {
    shape().prop_flat_map(|s| {
        let n = s.len();
        (Just(s), prop::collection::vec(-2.0 * PI..2.0 * PI, n))
    })
}

/// Headings that are either continuous or multiples of 15° (lattice-aligned: exact zeros in the
/// Gram matrix and repeated eigenvalues are common there).
fn stress_angle() -> impl Strategy<Value = f64> {
    prop_oneof![
        -2.0 * PI..2.0 * PI,
        (-24i32..24).prop_map(|k| k as f64 * PI / 12.0),
    ]
}

/// A rotation angle: continuous or a multiple of 30° (maps both lattices' directions to lattice
/// directions for the multiples of 60° and 90°).
fn rotation_angle() -> impl Strategy<Value = f64> {
    prop_oneof![0.0..2.0 * PI, (0i32..12).prop_map(|k| k as f64 * PI / 6.0),]
}

fn rotate(p: [f64; 2], alpha: f64) -> [f64; 2] {
    let (s, c) = alpha.sin_cos();
    [c * p[0] - s * p[1], s * p[0] + c * p[1]]
}

/// Case counts: full in release builds, fewer in debug builds (they are ~20× slower). The cases
/// come from a fixed seed, so every run (CI's included) checks the same inputs and a failure can
/// be rerun; set `PROPTEST_RNG_SEED` to draw others.
fn cases(release: u32) -> Config {
    let n = if cfg!(debug_assertions) {
        (release / 8).max(4)
    } else {
        release
    };
    // proptest reads PROPTEST_RNG_SEED itself; without it, a fixed seed instead of a random one.
    let default = Config::default();
    let rng_seed = match default.rng_seed {
        RngSeed::Random => RngSeed::Fixed(2508),
        chosen => chosen,
    };
    Config {
        cases: n,
        failure_persistence: None,
        rng_seed,
        ..default
    }
}

/// Skips heading vectors so ill-conditioned that f itself is only known to ~ε·cond² (relative):
/// with cond ≤ 1e4 that error is ≤ 2e-8 in absolute terms, far inside the 1e-9·f tolerance.
const MAX_COND_COMPARED: f64 = 1e4;

fn close_rel(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs())
}

fn solve(objective: &Objective) -> Solution {
    optimize(objective, &OptimizeSettings::default())
}

proptest! {
    #![proptest_config(cases(512))]

    /// (a) θ_i → θ_i + π for any subset of modules leaves f unchanged (row i changes sign).
    #[test]
    fn flipping_headings_by_pi_leaves_f_unchanged(
        (s, theta, mask) in shape_and_headings().prop_flat_map(|(s, t)| {
            let n = t.len();
            (Just(s), Just(t), prop::collection::vec(any::<bool>(), n))
        })
    ) {
        let obj = s.objective();
        let e = obj.evaluate_svd(&theta);
        prop_assume!(e.cond < MAX_COND_COMPARED);
        let flipped: Vec<f64> = theta
            .iter()
            .zip(&mask)
            .map(|(&t, &m)| if m { t + PI } else { t })
            .collect();
        let (f0, f1) = (obj.value(&theta), obj.value(&flipped));
        prop_assert!(
            close_rel(f0, f1, 1e-9),
            "f(θ) = {f0:.15e} but f(θ with θ_i + π on {mask:?}) = {f1:.15e} (Δ = {:.3e}, cond {:.3e})",
            f1 - f0,
            e.cond
        );
    }

    /// (b) Rotating every position and every heading by α leaves f unchanged; so does the
    /// reflection (x, y) → (x, −y) with θ → −θ.
    #[test]
    fn rotating_or_reflecting_positions_and_headings_leaves_f_unchanged(
        (s, theta) in shape_and_headings(),
        alpha in rotation_angle(),
    ) {
        let f = s.formation();
        let pos = f.positions();
        let obj = Objective::new(&pos, f.wheel_radius);
        let e = obj.evaluate_svd(&theta);
        prop_assume!(e.cond < MAX_COND_COMPARED);
        let f0 = obj.value(&theta);

        let rot_pos: Vec<[f64; 2]> = pos.iter().map(|&p| rotate(p, alpha)).collect();
        let rot_theta: Vec<f64> = theta.iter().map(|t| t + alpha).collect();
        let f_rot = Objective::new(&rot_pos, f.wheel_radius).value(&rot_theta);
        prop_assert!(
            close_rel(f0, f_rot, 1e-9),
            "rotation by α = {alpha}: f = {f0:.15e} but rotated f = {f_rot:.15e} (Δ = {:.3e})",
            f_rot - f0
        );

        let ref_pos: Vec<[f64; 2]> = pos.iter().map(|p| [p[0], -p[1]]).collect();
        let ref_theta: Vec<f64> = theta.iter().map(|t| -t).collect();
        let f_ref = Objective::new(&ref_pos, f.wheel_radius).value(&ref_theta);
        prop_assert!(
            close_rel(f0, f_ref, 1e-9),
            "reflection y → −y, θ → −θ: f = {f0:.15e} but reflected f = {f_ref:.15e} (Δ = {:.3e})",
            f_ref - f0
        );
    }

    /// (c) Translating the input centers changes nothing: positions() re-centres on the centroid.
    #[test]
    fn translating_the_input_changes_nothing(
        (s, theta) in shape_and_headings(),
        shift in (-20.0..20.0f64, -20.0..20.0f64),
    ) {
        let f = s.formation();
        let moved: Vec<[f64; 2]> = s
            .centers
            .iter()
            .map(|c| [c[0] + shift.0, c[1] + shift.1])
            .collect();
        let g = Formation::from_centers("moved", &moved).unwrap_or_else(|e| {
            panic!("translated formation rejected (shift {shift:?}): {e}")
        });
        let (p, q) = (f.positions(), g.positions());
        for (i, (a, b)) in p.iter().zip(&q).enumerate() {
            prop_assert!(
                (a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12,
                "module {i}: structure-frame position {a:?} becomes {b:?} after shift {shift:?}"
            );
        }
        let (o1, o2) = (
            Objective::new(&p, f.wheel_radius),
            Objective::new(&q, g.wheel_radius),
        );
        prop_assert!(
            close_rel(o1.lower_bound(), o2.lower_bound(), 1e-12),
            "lower bound {} becomes {} after shift {shift:?}",
            o1.lower_bound(),
            o2.lower_bound()
        );
        let e = o1.evaluate_svd(&theta);
        prop_assume!(e.cond < MAX_COND_COMPARED);
        let (f1, f2) = (o1.value(&theta), o2.value(&theta));
        prop_assert!(
            close_rel(f1, f2, 1e-9),
            "f = {f1:.15e} becomes {f2:.15e} after shift {shift:?} (Δ = {:.3e})",
            f2 - f1
        );
    }

    /// (d) f(θ) ≥ LB for every θ, on both evaluation paths.
    #[test]
    fn objective_is_never_below_the_lower_bound((s, theta) in shape_and_headings()) {
        let obj = s.objective();
        let lb = obj.lower_bound();
        prop_assert!(lb.is_finite() && lb > 0.0, "lower bound {lb} is not a positive number");
        for (path, f) in [
            ("fast", obj.value(&theta)),
            ("svd", obj.evaluate_svd(&theta).objective),
        ] {
            prop_assert!(
                f >= lb * (1.0 - 1e-12),
                "{path} f(θ) = {f:.15e} is below the lower bound {lb:.15e} by {:.3e}",
                lb - f
            );
        }
    }

    /// A batch of heading vectors (lattice-aligned and continuous angles, one to nine vectors)
    /// gives every vector the bits of its single evaluation, through `evaluate_each`, `values`
    /// and `penalized_values`.
    #[test]
    fn a_batch_has_the_bits_of_single_evaluations(
        (s, thetas) in shape().prop_flat_map(|s| {
            let n = s.len();
            (Just(s), prop::collection::vec(prop::collection::vec(stress_angle(), n), 1..10))
        })
    ) {
        let obj = s.objective();
        let k = thetas.len();
        let (mut values, mut penalized, mut seen) = (vec![0.0; k], vec![0.0; k], Vec::new());
        obj.values(&thetas, &mut values);
        obj.penalized_values(&thetas, &mut penalized);
        obj.evaluate_each(&thetas, |j, e| seen.push((j, e)));
        prop_assert_eq!(seen.len(), k);
        for (j, theta) in thetas.iter().enumerate() {
            let one = obj.evaluate(theta);
            prop_assert_eq!(seen[j].0, j);
            let e = seen[j].1;
            prop_assert_eq!(
                [e.objective, e.cond, e.sigma_max, e.sigma_min].map(f64::to_bits),
                [one.objective, one.cond, one.sigma_max, one.sigma_min].map(f64::to_bits)
            );
            prop_assert_eq!((e.rank, e.method), (one.rank, one.method));
            prop_assert_eq!(values[j].to_bits(), one.objective.to_bits());
            prop_assert_eq!(penalized[j].to_bits(), obj.penalized(theta).to_bits());
        }
    }

    /// (g) Where evaluate() takes the fast Gram path, σ_max and σ_min agree with faer's SVD to
    /// 1e-10 relative (headings include lattice-aligned multiples of 15°).
    #[test]
    fn fast_path_agrees_with_svd(
        (s, theta) in shape().prop_flat_map(|s| {
            let n = s.len();
            (Just(s), prop::collection::vec(stress_angle(), n))
        })
    ) {
        let obj = s.objective();
        let fast = obj.evaluate(&theta);
        let svd = obj.evaluate_svd(&theta);
        if fast.method == Method::Gram {
            prop_assert_eq!(svd.rank, 3, "fast path used at a rank-deficient point: {:?} vs {:?}", fast, svd);
            prop_assert!(
                close_rel(fast.sigma_max, svd.sigma_max, 1e-10),
                "σ_max fast {:.17e} vs svd {:.17e} (rel {:.3e}); fast {:?}, svd {:?}",
                fast.sigma_max, svd.sigma_max, fast.sigma_max / svd.sigma_max - 1.0, fast, svd
            );
            prop_assert!(
                close_rel(fast.sigma_min, svd.sigma_min, 1e-10),
                "σ_min fast {:.17e} vs svd {:.17e} (rel {:.3e}); fast {:?}, svd {:?}",
                fast.sigma_min, svd.sigma_min, fast.sigma_min / svd.sigma_min - 1.0, fast, svd
            );
        } else {
            prop_assert_eq!(fast, svd, "the SVD fallback must return evaluate_svd's result");
        }
    }
}

proptest! {
    #![proptest_config(cases(48))]

    /// (d) Optimized solutions respect the lower bound: gap ≥ 0, consistent reported numbers,
    /// canonical headings in [0, π).
    #[test]
    fn optimized_solution_respects_the_lower_bound(s in shape()) {
        let obj = s.objective();
        let sol = solve(&obj);
        let lb = obj.lower_bound();
        prop_assert!(sol.gap >= 0.0, "gap {} < 0 (objective {}, LB {})", sol.gap, sol.objective, sol.lower_bound);
        prop_assert_eq!(sol.lower_bound, lb, "solution LB differs from objective LB");
        prop_assert!(
            (sol.objective - sol.lower_bound - sol.gap).abs() <= 1e-9,
            "gap {} ≠ objective {} − LB {}", sol.gap, sol.objective, sol.lower_bound
        );
        prop_assert!(
            sol.evaluation.objective >= lb * (1.0 - 1e-12),
            "SVD objective {:.15e} at the optimum is below LB {lb:.15e}", sol.evaluation.objective
        );
        prop_assert!(
            (sol.objective - sol.evaluation.objective).abs() <= 1e-9 * sol.objective,
            "reported objective {} vs its SVD evaluation {}", sol.objective, sol.evaluation.objective
        );
        let again = obj.evaluate_svd(&sol.headings).objective;
        prop_assert!(
            (again - sol.evaluation.objective).abs() <= 1e-9,
            "re-evaluating the returned headings gives {again}, the solution says {}", sol.evaluation.objective
        );
        prop_assert!(
            sol.headings.iter().all(|&t| (0.0..PI).contains(&t)),
            "headings not canonical in [0, π): {:?}", sol.headings
        );
    }

    /// (e) Rotating the formation by α gives the same optimum, and the rotated optimum's headings
    /// minus α are optimal for the original formation.
    #[test]
    fn rotated_formation_has_the_same_optimum(s in shape(), alpha in rotation_angle()) {
        let obj = s.objective();
        let sol = solve(&obj);
        let rotated: Vec<[f64; 2]> = s.centers.iter().map(|&c| rotate(c, alpha)).collect();
        let g = Formation::from_centers("rotated", &rotated)
            .unwrap_or_else(|e| panic!("rotated formation rejected (α = {alpha}): {e}"));
        let rot_obj = Objective::new(&g.positions(), g.wheel_radius);
        let rot_sol = solve(&rot_obj);
        prop_assert!(
            (rot_sol.objective - sol.objective).abs() <= 1e-6,
            "α = {alpha}: optimum {:.12} (gap {:.3e}, headings {:?}) but rotated optimum {:.12} (gap {:.3e}, headings {:?}); Δ = {:.3e}",
            sol.objective, sol.gap, sol.headings, rot_sol.objective, rot_sol.gap, rot_sol.headings,
            rot_sol.objective - sol.objective
        );
        let back: Vec<f64> = rot_sol.headings.iter().map(|t| t - alpha).collect();
        let f_back = obj.evaluate_svd(&back).objective;
        prop_assert!(
            (f_back - sol.objective).abs() <= 1e-6,
            "α = {alpha}: original f at rotated optimum − α = {f_back:.12}, optimum {:.12} (Δ = {:.3e}); θ_rot − α = {back:?}",
            sol.objective, f_back - sol.objective
        );
    }

    /// (f) Permuting the modules permutes the optimal headings.
    #[test]
    fn permuting_modules_permutes_the_optimal_headings(
        (s, perm) in shape().prop_flat_map(|s| {
            let n = s.len();
            (Just(s), Just((0..n).collect::<Vec<usize>>()).prop_shuffle())
        })
    ) {
        let obj = s.objective();
        let sol = solve(&obj);
        // Module k of the permuted formation is module perm[k] of the original.
        let permuted: Vec<[f64; 2]> = perm.iter().map(|&i| s.centers[i]).collect();
        let g = Formation::from_centers("permuted", &permuted)
            .unwrap_or_else(|e| panic!("permuted formation rejected ({perm:?}): {e}"));
        let p_obj = Objective::new(&g.positions(), g.wheel_radius);
        let p_sol = solve(&p_obj);
        prop_assert!(
            (p_sol.objective - sol.objective).abs() <= 1e-6,
            "permutation {perm:?}: optimum {:.12} (gap {:.3e}) but permuted optimum {:.12} (gap {:.3e}); Δ = {:.3e}",
            sol.objective, sol.gap, p_sol.objective, p_sol.gap, p_sol.objective - sol.objective
        );
        let mut back = vec![0.0; perm.len()];
        for (k, &i) in perm.iter().enumerate() {
            back[i] = p_sol.headings[k];
        }
        let f_back = obj.evaluate_svd(&back).objective;
        prop_assert!(
            (f_back - sol.objective).abs() <= 1e-6,
            "permutation {perm:?}: original f at the permuted-back optimum = {f_back:.12}, optimum {:.12} (Δ = {:.3e}); headings {back:?}",
            sol.objective, f_back - sol.objective
        );
    }

    /// (g) The fast path also agrees with the SVD at and next to the optimum, where the top two
    /// eigenvalues of MᵀM coincide.
    #[test]
    fn fast_path_agrees_with_svd_near_the_optimum(
        (s, nudge) in shape().prop_flat_map(|s| {
            let n = s.len();
            (Just(s), prop::collection::vec(-1e-6..1e-6f64, n))
        })
    ) {
        let obj = s.objective();
        let sol = solve(&obj);
        let nudged: Vec<f64> = sol.headings.iter().zip(&nudge).map(|(t, d)| t + d).collect();
        for (label, theta) in [("optimum", &sol.headings), ("nudged optimum", &nudged)] {
            let fast = obj.evaluate(theta);
            let svd = obj.evaluate_svd(theta);
            if fast.method == Method::Gram {
                prop_assert!(
                    close_rel(fast.sigma_max, svd.sigma_max, 1e-10)
                        && close_rel(fast.sigma_min, svd.sigma_min, 1e-10),
                    "{label} θ = {theta:?}: fast {fast:?} vs svd {svd:?} (rel σ_max {:.3e}, σ_min {:.3e})",
                    fast.sigma_max / svd.sigma_max - 1.0, fast.sigma_min / svd.sigma_min - 1.0
                );
            }
        }
    }

    /// (h) Determinism: the same seed gives bit-identical headings, on 1 or 2 threads.
    #[test]
    fn same_seed_gives_identical_results_on_any_thread_count(
        s in shape(),
        seed in any::<u64>(),
        starts in 1usize..=10,
    ) {
        let obj = s.objective();
        let opts = OptimizeSettings { seed, starts, ..OptimizeSettings::default() };
        let a = optimize(&obj, &opts);
        let b = optimize(&obj, &opts);
        let c = optimize(&obj, &OptimizeSettings { threads: 2, ..opts.clone() });
        let bits = |x: &Solution| x.headings.iter().map(|t| t.to_bits()).collect::<Vec<u64>>();
        prop_assert_eq!(bits(&a), bits(&b), "two runs, same seed {}: {:?} vs {:?}", seed, a.headings, b.headings);
        prop_assert_eq!(bits(&a), bits(&c), "threads 1 vs 2, seed {}: {:?} vs {:?}", seed, a.headings, c.headings);
        prop_assert_eq!(a.objective.to_bits(), c.objective.to_bits(), "objective {} vs {}", a.objective, c.objective);
        prop_assert_eq!(a.evaluations, c.evaluations, "evaluation count, threads 1 vs 2");
        prop_assert_eq!(a.origin, c.origin, "origin, threads 1 vs 2");
    }
}

/// The generator itself: right size, always a valid (connected, non-overlapping) formation, and
/// both compact and straight shapes occur.
#[test]
fn generator_produces_valid_varied_animals() {
    for n in 3..=12 {
        for t in [false, true] {
            for k in 0..50u32 {
                let choices: Vec<u32> = (0..12u32)
                    .map(|i| {
                        (k.wrapping_mul(2_654_435_761) ^ i.wrapping_mul(40_503)).rotate_left(i)
                    })
                    .collect();
                let s = grow(t, n, &choices);
                assert_eq!(s.cells.len(), n, "{s:?}");
                assert_eq!(s.formation().len(), n, "{s:?}");
            }
        }
    }
    // Always extending the last cell along the first free direction gives a straight line.
    for t in [false, true] {
        let p = grow(t, 6, &[0x8000_0000; 12]).formation().positions();
        assert!(p.iter().all(|q| q[1].abs() < 1e-12), "not a line: {p:?}");
    }
    // Always picking the first frontier cell of the whole shape stays compact (not a line).
    let p = grow(true, 7, &[1; 12]).formation().positions();
    assert!(
        p.iter().any(|q| q[1].abs() > 1e-3),
        "unexpectedly a line: {p:?}"
    );
}

proptest! {
    #![proptest_config(cases(64))]

    /// (g) The energy bound Σω² ≤ σ_max²‖V‖² holds at every step of a structure simulation, for
    /// any formation, full-rank headings, trajectory, offset, delay, noise and saturation; the
    /// reported energy is Σ Σω² Δt of the recorded wheel speeds.
    #[test]
    fn energy_bound_holds_at_every_simulation_step(
        (s, theta) in shape_and_headings(),
        which in 0usize..5,
        offset in prop::array::uniform3(-0.05f64..0.05),
        delay_steps in 0usize..4,
        noise in 0.0f64..0.002,
        seed in any::<u64>(),
        saturation in any::<bool>(),
    ) {
        use omniform::sim::{simulate, SimSettings, Structure};
        use omniform::trajectory::Trajectory;
        let f = s.formation();
        let structure = match Structure::new(&f.positions(), &theta, f.wheel_radius) {
            Ok(st) => st,
            Err(_) => return Ok(()), // rank-deficient: refused, not simulated
        };
        prop_assume!(structure.evaluation().cond < MAX_COND_COMPARED);
        let spec = ["line:direction=0.3", "circle:spin=0.05", "figure8", "spin-translate", "s-curve"][which];
        let tr = Trajectory::parse(spec).unwrap();
        let cfg = SimSettings {
            duration: 15.0,
            delay: delay_steps as f64 * 0.01,
            noise_position: noise,
            noise_heading: 10.0 * noise,
            seed,
            saturation,
            initial_offset: offset,
            ..SimSettings::default()
        };
        let (rep, trace) = simulate(&structure, &tr, &cfg).unwrap();
        let trace = trace.unwrap();
        prop_assert!(rep.bound_holds, "bound failed at {} steps: {rep:?}", rep.bound_violations);
        let s2 = structure.sigma_max_sq();
        let mut e = 0.0;
        for k in 0..trace.t.len() {
            let v = trace.twist[k];
            let p: f64 = trace.wheels_at(k).iter().map(|w| w * w).sum();
            prop_assert!(p <= s2 * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) * (1.0 + 1e-9) + 1e-300);
            if saturation {
                prop_assert!(trace.wheels_at(k).iter().all(|w| w.abs() <= cfg.max_wheel_speed * (1.0 + 1e-12)));
            }
            e += p * cfg.dt;
        }
        prop_assert!((e - rep.energy).abs() <= 1e-9 * e.max(1e-300));
    }
}

proptest! {
    #![proptest_config(cases(256))]

    /// (h) Every built-in trajectory's analytic velocity and acceleration match central differences
    /// of its pose and velocity, for random parameters and times.
    #[test]
    fn trajectory_derivatives_match_finite_differences(
        which in 0usize..5,
        a in 0.05f64..0.5,
        b in 0.01f64..0.06,
        c in -1.0f64..1.0,
        frac in 0.0f64..1.0,
    ) {
        use omniform::trajectory::Trajectory;
        let spec = match which {
            0 => format!("line:speed={b},direction={c},heading={}", 2.0 * c),
            1 => format!("circle:radius={a},speed={b},heading={c},spin={}", 0.1 * c),
            2 => format!("figure8:size={a},period={},heading_amplitude={c}", 20.0 + 100.0 * a),
            3 => format!("spin-translate:speed={b},direction={c},rate={}", 0.2 * c),
            _ => format!("s-curve:speed={b},amplitude={},wavelength={}", 0.5 * a, 0.3 + a),
        };
        let tr = Trajectory::parse(&spec).unwrap();
        let t = 0.5 + frac * tr.default_duration();
        let h = 1e-4;
        let (lo, mid, hi) = (tr.sample(t - h), tr.sample(t), tr.sample(t + h));
        for k in 0..3 {
            let dv = (hi.pose[k] - lo.pose[k]) / (2.0 * h);
            let da = (hi.velocity[k] - lo.velocity[k]) / (2.0 * h);
            let scale_v = 1e-6 * (1.0 + mid.velocity[k].abs());
            let scale_a = 1e-6 * (1.0 + mid.acceleration[k].abs());
            prop_assert!((dv - mid.velocity[k]).abs() < scale_v, "{spec} t={t} k={k}: v {} vs {dv}", mid.velocity[k]);
            prop_assert!((da - mid.acceleration[k]).abs() < scale_a, "{spec} t={t} k={k}: a {} vs {da}", mid.acceleration[k]);
        }
    }
}

/// The formation of `centers` listed in `order`, with the structure origin at `origin` (metres)
/// when given, read through the validator like a file.
fn listed(centers: &[[f64; 2]], order: &[usize], origin: Option<[f64; 2]>) -> Formation {
    let modules: Vec<serde_json::Value> = order
        .iter()
        .map(
            |&i| serde_json::json!({"id": format!("m{i}"), "x": centers[i][0], "y": centers[i][1]}),
        )
        .collect();
    let mut file = serde_json::json!({"name": "listed", "modules": modules});
    if let Some(o) = origin {
        file["origin"] = serde_json::json!(o);
    }
    Formation::from_json_str(&file.to_string(), "listed.json", "listed")
        .unwrap_or_else(|e| panic!("rejected: {e}"))
}

proptest! {
    #![proptest_config(cases(32))]

    /// (i) Module order never changes the optimum, bit for bit, for the centroid origin and for
    /// origins up to the farthest the validator accepts (100 × (radius + d) from the centroid).
    #[test]
    fn any_module_order_gives_bit_identical_optima_even_for_far_origins(
        (s, perm) in shape().prop_flat_map(|s| {
            let n = s.len();
            (Just(s), Just((0..n).collect::<Vec<usize>>()).prop_shuffle())
        }),
        far in prop_oneof![Just(None), (0.0f64..0.99, 0.0..2.0 * PI).prop_map(Some)],
    ) {
        let base = s.formation();
        let origin = far.map(|(frac, angle)| {
            let c = base.origin_point();
            let rho = base.positions().iter().map(|p| p[0].hypot(p[1])).fold(0.0, f64::max);
            let dist = frac * 100.0 * (rho + D);
            [c[0] + dist * angle.cos(), c[1] + dist * angle.sin()]
        });
        let identity: Vec<usize> = (0..s.len()).collect();
        let (a, b) = (listed(&s.centers, &identity, origin), listed(&s.centers, &perm, origin));
        let opts = OptimizeSettings { starts: 2, threads: 1, ..OptimizeSettings::default() };
        let sa = optimize(&Objective::new(&a.positions(), a.wheel_radius), &opts);
        let sb = optimize(&Objective::new(&b.positions(), b.wheel_radius), &opts);
        prop_assert_eq!(sa.objective.to_bits(), sb.objective.to_bits(), "origin {:?}", origin);
        for (k, &i) in perm.iter().enumerate() {
            prop_assert_eq!(sa.headings[i].to_bits(), sb.headings[k].to_bits(), "module {}", i);
        }
    }
}

proptest! {
    #![proptest_config(cases(48))]

    /// (j) Near-singular headings (equal up to 10⁻¹..10⁻¹² rad): the simulator either refuses
    /// them (rank-deficient, or cond beyond `MAX_SIMULATED_COND`) or its energy bound holds.
    #[test]
    fn near_singular_headings_are_refused_or_keep_the_energy_bound(
        (s, jitter) in shape().prop_flat_map(|s| {
            let n = s.len();
            (Just(s), prop::collection::vec(-1.0f64..1.0, n))
        }),
        base in 0.0f64..PI,
        exponent in 1i32..=12,
        which in 0usize..3,
    ) {
        use omniform::sim::{simulate, SimError, SimSettings, Structure, MAX_SIMULATED_COND};
        use omniform::trajectory::Trajectory;
        let f = s.formation();
        let scale = 10f64.powi(-exponent);
        let theta: Vec<f64> = jitter.iter().map(|j| base + scale * j).collect();
        let structure = match Structure::new(&f.positions(), &theta, f.wheel_radius) {
            Ok(st) => st,
            Err(SimError::RankDeficient { .. }) => return Ok(()),
            Err(SimError::NearSingular { cond, .. }) => {
                prop_assert!(cond > MAX_SIMULATED_COND);
                return Ok(());
            }
            Err(e) => return Err(TestCaseError::fail(format!("unexpected error {e}"))),
        };
        let tr = Trajectory::parse(["figure8", "line:direction=0.3", "circle"][which]).unwrap();
        let cfg = SimSettings { duration: 5.0, record: false, ..SimSettings::default() };
        let (rep, _) = simulate(&structure, &tr, &cfg).unwrap();
        prop_assert!(
            rep.bound_holds,
            "cond {:.3e}: bound failed at {} steps (min relative slack {:.3e})",
            structure.evaluation().cond, rep.bound_violations, rep.bound_min_relative_slack
        );
    }
}

/// The case a random draw of `rotated_formation_has_the_same_optimum` once found: a bent
/// 3-module triangle turned by α = 5.546 rad, where four kink starts ended on a kink 0.7 % above
/// the optimum (1938.716 instead of 1924.949). Small formations now run more kink starts.
#[test]
fn the_turned_bent_triangle_finds_the_same_optimum() {
    let centers = [
        [0.0, 0.0],
        [-0.05, -0.08660254037844387],
        [-0.15000000000000002, -0.08660254037844387],
    ];
    let alpha = 5.5462387507432105;
    let f = Formation::from_centers("bent", &centers).unwrap();
    let turned: Vec<[f64; 2]> = centers.iter().map(|&c| rotate(c, alpha)).collect();
    let g = Formation::from_centers("turned", &turned).unwrap();
    let a = solve(&Objective::new(&f.positions(), f.wheel_radius));
    let b = solve(&Objective::new(&g.positions(), g.wheel_radius));
    assert!(
        (a.objective - 1924.948500523803).abs() < 1e-6,
        "{}",
        a.objective
    );
    assert!(
        (b.objective - a.objective).abs() <= 1e-6,
        "{} vs {}",
        b.objective,
        a.objective
    );
}
