//! The branch-and-bound certificate (`optimize --certify`) and the σ-weight W of
//! f = cond + W·σ_max²: the certified bound is never beaten by exhaustive grids, dense sampling
//! or polish; it is never below LB; a weak incumbent is never "proven"; W = 1 is the paper's f.

use std::f64::consts::PI;

use omniform::formation::families::{self, axial_to_xy};
use omniform::optimize::certify::{certify, CertificateStatus, CertifySettings};
use omniform::optimize::{certify_solution, kink, optimize, OptimizeSettings, SolverChoice};
use omniform::{Formation, Objective};
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};

fn objective_of(f: &Formation) -> Objective {
    Objective::new(&f.positions(), f.wheel_radius)
}

fn settings(node_limit: u64) -> CertifySettings {
    CertifySettings::new(1e-9, node_limit).unwrap()
}

/// Every point of the grid with `steps` headings per module over [0, π)ⁿ: (best f, its θ).
fn grid_minimum(obj: &Objective, steps: usize) -> (f64, Vec<f64>) {
    let n = obj.len();
    let mut idx = vec![0usize; n];
    let mut best = (f64::INFINITY, vec![0.0; n]);
    loop {
        let theta: Vec<f64> = idx.iter().map(|&k| k as f64 * PI / steps as f64).collect();
        let v = obj.value(&theta);
        if v < best.0 {
            best = (v, theta);
        }
        let mut i = 0;
        while i < n {
            idx[i] += 1;
            if idx[i] < steps {
                break;
            }
            idx[i] = 0;
            i += 1;
        }
        if i == n {
            return best;
        }
    }
}

#[test]
fn exhaustive_grids_of_three_and_four_modules_never_beat_the_certified_bound() {
    let shapes = [
        Formation::from_centers("line-3", &[[0.0, 0.0], [0.1, 0.0], [0.2, 0.0]]).unwrap(),
        Formation::from_centers("bent-3", &[[0.0, 0.0], [0.1, 0.0], [0.1, 0.1]]).unwrap(),
        families::line(4).unwrap(),
        Formation::from_centers("l-4", &[[0.0, 0.0], [0.1, 0.0], [0.2, 0.0], [0.2, 0.1]]).unwrap(),
    ];
    for f in &shapes {
        let obj = objective_of(f);
        let mut s = optimize(&obj, &OptimizeSettings::default());
        certify_solution(&obj, &mut s, &settings(200_000));
        let c = s.certificate.clone().unwrap();
        assert_eq!(c.status, CertificateStatus::Proven, "{}: {c:?}", f.name);
        let steps = if f.len() == 3 { 48 } else { 20 };
        let (grid_best, theta) = grid_minimum(&obj, steps);
        assert!(
            grid_best >= c.lower_bound,
            "{}: grid {grid_best} < {c:?}",
            f.name
        );
        // Polishing the grid's best point reaches the incumbent (and never goes below the bound).
        let polished = kink::polish(&obj, &theta).map_or(grid_best, |p| p.1.min(grid_best));
        assert!(polished >= c.lower_bound, "{}: polish {polished}", f.name);
        assert!(
            polished <= s.objective + 1e-6 || grid_best <= s.objective + 1e-3,
            "{}: polish {polished} vs incumbent {}",
            f.name,
            s.objective
        );
        assert!(c.lower_bound >= s.objective * (1.0 - 1e-9) && c.gap >= 0.0);
    }
}

/// A random connected shape of `n` modules on the triangular lattice.
fn random_shape(rng: &mut StdRng, n: usize) -> Formation {
    let nbrs = [(1, 0), (-1, 0), (0, 1), (0, -1), (1, -1), (-1, 1)];
    let mut cells = vec![(0i64, 0i64)];
    while cells.len() < n {
        let (q, r) = cells[rng.random_range(0..cells.len())];
        let (dq, dr) = nbrs[rng.random_range(0..6)];
        let c = (q + dq, r + dr);
        if !cells.contains(&c) {
            cells.push(c);
        }
    }
    let centers: Vec<[f64; 2]> = cells.iter().map(|&(q, r)| axial_to_xy(q, r)).collect();
    Formation::from_centers("random", &centers).unwrap()
}

#[test]
fn dense_sampling_of_random_formations_never_goes_below_the_certified_bound() {
    let mut rng = StdRng::seed_from_u64(13);
    for k in 0..6 {
        let f = random_shape(&mut rng, 3 + k % 4);
        let obj = objective_of(&f);
        let s = optimize(&obj, &OptimizeSettings::default());
        let out = certify(&obj, s.objective, &settings(3_000));
        let c = out.certificate;
        assert!(c.lower_bound >= obj.lower_bound() - 1e-12, "{c:?}");
        assert!(c.lower_bound <= s.objective, "{c:?} {}", s.objective);
        assert_sampling_stays_above(&obj, &s.headings, &c, &mut rng, &format!("shape {k}"));
    }
}

/// 20,000 samples of f, half uniform over [0, π)ⁿ, half within 0.05 rad of `optimum` (where the
/// bound is tightest), are all at least the certified bound.
fn assert_sampling_stays_above(
    obj: &Objective,
    optimum: &[f64],
    c: &omniform::optimize::certify::Certificate,
    rng: &mut StdRng,
    label: &str,
) {
    for j in 0..20_000 {
        let theta: Vec<f64> = optimum
            .iter()
            .map(|&t| {
                if j % 2 == 0 {
                    rng.random::<f64>() * PI
                } else {
                    t + 0.05 * (rng.random::<f64>() - 0.5)
                }
            })
            .collect();
        let v = obj.evaluate_svd(&theta).objective;
        assert!(
            v >= c.lower_bound,
            "{label}: f {v} < bound {c:?} at {theta:?}"
        );
    }
}

#[test]
fn a_weak_incumbent_is_improved_or_left_open_never_proven() {
    let f = Formation::from_centers(
        "p",
        &[[0.0, 0.0], [0.1, 0.0], [-0.1, 0.0], [0.0, 0.1], [0.1, -0.1]],
    )
    .unwrap();
    let obj = objective_of(&f);
    let strong = optimize(&obj, &OptimizeSettings::default());
    let weak_settings = OptimizeSettings {
        solver: SolverChoice::NelderMead,
        starts: 1,
        polish: false,
        ..OptimizeSettings::default()
    };
    let weak = optimize(&obj, &weak_settings);
    assert!(
        weak.objective > strong.objective + 1e-3,
        "the search-off run is weak"
    );
    // Against the weak value itself: never proven.
    let out = certify(&obj, weak.objective, &settings(2_000));
    assert_eq!(out.certificate.status, CertificateStatus::Open);
    assert!(
        out.better.is_some(),
        "the branch and bound sees better box centres"
    );
    // Through certify_solution the headings are improved; proven only once they are optimal.
    let mut s = weak.clone();
    certify_solution(&obj, &mut s, &settings(2_000));
    assert!(s.objective < weak.objective);
    let c = s.certificate.unwrap();
    if c.status == CertificateStatus::Proven {
        assert!(s.objective <= strong.objective * (1.0 + 1e-9), "{c:?}");
    }
}

#[test]
fn sigma_weight_one_is_the_papers_objective_bit_for_bit() {
    let f = families::grid(2, 3).unwrap();
    let a = objective_of(&f);
    let b = objective_of(&f).with_sigma_weight(1.0).unwrap();
    let (sa, sb) = (
        optimize(&a, &OptimizeSettings::default()),
        optimize(&b, &OptimizeSettings::default()),
    );
    assert_eq!(sa.headings, sb.headings);
    assert_eq!(sa.objective.to_bits(), sb.objective.to_bits());
    assert_eq!(sa.evaluations, sb.evaluations);
    assert_eq!(a.lower_bound().to_bits(), b.lower_bound().to_bits());
    assert!(objective_of(&f).with_sigma_weight(0.0).is_err());
    assert!(objective_of(&f).with_sigma_weight(f64::NAN).is_err());
}

#[test]
fn weighted_lower_bound_holds_and_is_reached_in_closed_form() {
    let mut rng = StdRng::seed_from_u64(17);
    for w in [1e-6, 1e-3, 0.5, 4.0] {
        for k in 0..4 {
            let f = random_shape(&mut rng, 3 + 2 * k);
            let obj = objective_of(&f).with_sigma_weight(w).unwrap();
            for _ in 0..500 {
                let theta: Vec<f64> = (0..obj.len()).map(|_| rng.random::<f64>() * PI).collect();
                let e = obj.evaluate_svd(&theta);
                assert!(e.objective >= obj.lower_bound() * (1.0 - 1e-12), "W {w}");
                let expect = e.cond + w * e.sigma_max * e.sigma_max;
                assert!((e.objective - expect).abs() <= 1e-12 * expect);
            }
        }
        // Ring of 6, tangential headings: cond = √(6/(2·6·d²)) = √50 and σ_max² = 3/R².
        let ring = families::ring(6).unwrap();
        let obj = objective_of(&ring).with_sigma_weight(w).unwrap();
        let closed = 50f64.sqrt() + w * 3.0 / (0.028f64 * 0.028);
        assert!((obj.lower_bound() - closed).abs() <= 1e-9 * closed);
        let s = optimize(&obj, &OptimizeSettings::default());
        assert!(s.gap <= 1e-9 * closed, "W {w}: gap {}", s.gap);
        // The certificate follows W too.
        let c = certify(&obj, s.objective, &settings(1_000)).certificate;
        assert_eq!(c.status, CertificateStatus::Proven, "W {w}: {c:?}");
    }
}

#[test]
fn a_small_sigma_weight_moves_the_optimum_off_the_energy_floor() {
    // With W → 0 only cond matters: the optimum of the L tetromino trades energy for cond.
    let f =
        Formation::from_centers("l-4", &[[0.0, 0.0], [0.1, 0.0], [0.2, 0.0], [0.2, 0.1]]).unwrap();
    let paper = optimize(&objective_of(&f), &OptimizeSettings::default());
    let obj = objective_of(&f).with_sigma_weight(1e-4).unwrap();
    let light = optimize(&obj, &OptimizeSettings::default());
    assert!(light.evaluation.cond <= paper.evaluation.cond + 1e-9);
    assert!(light.objective <= obj.value(&paper.headings) + 1e-9);
}

#[test]
fn symmetric_formations_reduced_at_the_root_are_never_beaten_anywhere_in_the_cube() {
    // The flower (D6 fixes its centre module) and a mirror-symmetric T: the certificate searches
    // a fundamental arc of one heading, but its bound must hold for every heading vector.
    let mut centers = vec![[0.0, 0.0]];
    centers.extend((0..6).map(|k| axial_to_xy([1, 0, -1, -1, 0, 1][k], [0, 1, 1, 0, -1, -1][k])));
    let flower = Formation::from_centers("flower", &centers).unwrap();
    let tee =
        Formation::from_centers("t", &[[0.0, 0.0], [0.1, 0.0], [0.2, 0.0], [0.1, 0.1]]).unwrap();
    let mut rng = StdRng::seed_from_u64(7);
    for f in [&flower, &tee] {
        let obj = objective_of(f);
        let s = optimize(&obj, &OptimizeSettings::default());
        let c = certify(&obj, s.objective, &settings(4_000)).certificate;
        assert!(c.lower_bound <= s.objective && c.lower_bound >= obj.lower_bound() - 1e-12);
        assert_sampling_stays_above(&obj, &s.headings, &c, &mut rng, &f.name);
    }
}

/// The free polyhex `index` (from 1, as in sweep's names polyhex-N-IIII) of n modules.
fn polyhex(n: usize, index: usize) -> Formation {
    lattice_shape(
        omniform::sweep::enumerate::Lattice::Triangular,
        "polyhex",
        n,
        index,
    )
}

/// The free shape number `index` (from 1) of `n` cells on `lattice`, 0.1 m apart, named as
/// `sweep` names it (`family`-n-index).
fn lattice_shape(
    lattice: omniform::sweep::enumerate::Lattice,
    family: &str,
    n: usize,
    index: usize,
) -> Formation {
    use omniform::sweep::enumerate::{centers, free_shapes};
    let cells = &free_shapes(lattice, n)[index - 1];
    let name = format!("{family}-{n}-{index:04}");
    Formation::from_centers(&name, &centers(lattice, cells, 0.1)).unwrap()
}

/// Optimizes and certifies every shape at the sweep's limit: each must be proven, its result
/// untouched by the certificate, and no sampled point below the certified bound.
fn assert_proven_at_the_sweep_limit(shapes: &[Formation], rng: &mut StdRng) {
    use omniform::optimize::certify::SWEEP_NODE_LIMIT;
    for f in shapes {
        let obj = objective_of(f);
        let mut s = optimize(&obj, &OptimizeSettings::default());
        let before = (s.headings.clone(), s.objective);
        certify_solution(&obj, &mut s, &settings(SWEEP_NODE_LIMIT));
        let c = s.certificate.clone().unwrap();
        assert_eq!(c.status, CertificateStatus::Proven, "{}: {c:?}", f.name);
        assert!(
            c.nodes < SWEEP_NODE_LIMIT && c.gap <= 1e-9 * s.objective,
            "{}: {c:?}",
            f.name
        );
        // The optimizer's result is untouched (the certificate found nothing better).
        assert_eq!((s.headings.clone(), s.objective), before, "{}", f.name);
        assert_sampling_stays_above(&obj, &s.headings, &c, rng, &f.name);
    }
}

#[test]
fn shapes_that_were_open_at_the_sweep_limit_are_now_proven_and_never_beaten() {
    // Every polyhex of 3 and 4 modules (polyhex-4-0005 stayed open at 20,000 boxes with the
    // centre-eigenvector densities; the separating phase proves it in under 1,000), and
    // polyhex-6-0001 (open at 20,000 before, under 10,000 boxes now).
    let mut shapes: Vec<Formation> = (1..=3).map(|k| polyhex(3, k)).collect();
    shapes.extend((1..=7).map(|k| polyhex(4, k)));
    shapes.push(polyhex(6, 1));
    assert_proven_at_the_sweep_limit(&shapes, &mut StdRng::seed_from_u64(25));
}

/// The free polyomino number `index` (from 1) of `n` cells, 0.1 m apart, named as `sweep` does.
fn polyomino(n: usize, index: usize) -> Formation {
    lattice_shape(
        omniform::sweep::enumerate::Lattice::Square,
        "polyomino",
        n,
        index,
    )
}

#[test]
fn the_global_dual_proves_shapes_that_were_open_at_the_sweep_limit_and_none_is_beaten() {
    use omniform::optimize::certify::SWEEP_NODE_LIMIT;
    // Open at 20,000 boxes before the global dual (relative gaps 1.7e-6, 6.8e-8, 2.5e-7, and
    // every shape of 7 modules but one): proven within the limit now. The 2×3 rectangle is
    // proven on the root box alone.
    let shapes = [
        polyhex(6, 73),
        polyhex(6, 38),
        polyhex(6, 36),
        polyhex(7, 125),
        polyhex(7, 243),
        polyomino(7, 55),
        polyomino(7, 106),
    ];
    let mut rng = StdRng::seed_from_u64(2025);
    assert_proven_at_the_sweep_limit(&shapes, &mut rng);
    let rect = Formation::from_centers(
        "rectangle",
        &(0..6)
            .map(|k| [0.1 * (k % 3) as f64, 0.1 * (k / 3) as f64])
            .collect::<Vec<_>>(),
    )
    .unwrap();
    let obj = objective_of(&rect);
    let mut s = optimize(&obj, &OptimizeSettings::default());
    certify_solution(&obj, &mut s, &settings(SWEEP_NODE_LIMIT));
    let c = s.certificate.clone().unwrap();
    assert_eq!((c.status, c.nodes), (CertificateStatus::Proven, 0), "{c:?}");
    assert_sampling_stays_above(&obj, &s.headings, &c, &mut rng, "rectangle");
}

#[test]
fn the_floor_gain_and_flat_terms_prove_shapes_that_were_open_at_the_sweep_limit() {
    // Open at 20,000 boxes with the global dual alone: polyhex-5-0005 and -6-0081 stopped on the
    // dual's plateau (√λ̂₁ − √(n/2))/√λ̂₃ of 1.6e-9 and 9.2e-10 (relative), which the floor gain
    // cuts to a fifth (proven in 475 and 19,813 boxes); polyhex-6-0009 on 5.4e-7 from a nearly
    // flat module term that took the circle's minimum (2,439 boxes now).
    let shapes = [polyhex(5, 5), polyhex(6, 9), polyhex(6, 81)];
    assert_proven_at_the_sweep_limit(&shapes, &mut StdRng::seed_from_u64(2026));
}

#[test]
fn the_tilted_top_pair_proves_shapes_that_were_open_at_the_sweep_limit() {
    // Open at 20,000 boxes before the tilt search (relative gaps 4.6e-9, 2.6e-8, 2.8e-6 and
    // 5.4e-7): boxes 1e-2 to 5e-2 rad from the optimum, where the top pair's plane turns toward
    // e₃ and no untilted form came within 5e-9 of f. With axes tilted toward e₃ they are proven.
    let shapes = [
        polyhex(6, 79),
        polyomino(6, 35),
        polyhex(7, 324),
        polyomino(7, 98),
    ];
    assert_proven_at_the_sweep_limit(&shapes, &mut StdRng::seed_from_u64(2027));
}

#[test]
fn recentring_on_the_boxes_minimizer_proves_polyhexes_of_eight_left_open() {
    // Open at 20,000 boxes with the tilt search at the box centre's eigenvectors alone
    // (relative gaps 9.6e-9 and 1.1e-7): on wide boxes those eigenvectors are far from the ones
    // where the box's minimum sits. Linearized again there, they are proven.
    let shapes = [polyhex(8, 1394), polyhex(8, 1153)];
    assert_proven_at_the_sweep_limit(&shapes, &mut StdRng::seed_from_u64(2028));
}

#[test]
fn splitting_where_the_floor_form_loses_most_proves_the_3x4_grid_at_the_sweep_limit() {
    // Open at 20,000 boxes when the split followed the joint form's losses among coordinates at
    // least a quarter as wide as the widest: the 3×4 grid at 1.3e-7 (relative; proven only at
    // 163,604 boxes), polyhex-8-0958 at 2.7e-8 and -0339 at 1.0e-9. The grid's open boxes lay
    // around a second valley (a point 2.3e-5 above the optimum with the inner modules at
    // (0.1, 0.1) and (0.2, 0.1) at 129° and 25° instead of 37° and 143°), wide in those two
    // headings, which the joint form (not the form that set the bound there) ranked below
    // narrower ones. Split where the floor form the box ended with loses most, among the widest
    // and those half as wide, all three are proven.
    let shapes = [
        families::grid(3, 4).unwrap(),
        polyhex(8, 958),
        polyhex(8, 339),
    ];
    assert_proven_at_the_sweep_limit(&shapes, &mut StdRng::seed_from_u64(2029));
}
