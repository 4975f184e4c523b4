//! How much of each search stage runs for a formation of n modules, and what the searches did.
//!
//! The derivative-free searches cost O(n²) memory at full size (a Nelder-Mead simplex has n + 1
//! vertices of n headings, a swarm 20 + n particles of n) and the kink polish O(n²) memory and
//! O(n³) time (a dense KKT matrix), so above [`LARGE_FORMATION`] modules they run on a budget that
//! is O(n) in memory and time per evaluation. Large compact formations need no more: their floor is
//! wide, and the floor polish (minimum-norm Newton steps onto an isotropic floor point) reaches the
//! lower bound itself, which certifies the result.

use super::Origin;

/// Formations with more modules than this get the large-formation [`Budget`].
pub const LARGE_FORMATION: usize = 256;

/// Headings each Nelder-Mead start moves in a large formation (the rest keep the start's values).
pub const LARGE_NELDER_MEAD_BLOCK: usize = 32;

/// Particles per swarm in a large formation (20 + n below [`LARGE_FORMATION`]).
pub const LARGE_SWARM_PARTICLES: usize = 64;

/// Largest formation the kink polish runs on: its KKT matrix is dense, (n + 1)² entries, and each
/// Newton step factors it in O(n³).
pub const KINK_MAX_MODULES: usize = 512;

/// A large formation's best candidate is kink-polished only when its gap exceeds this share of f.
pub(super) const LARGE_KINK_GAP: f64 = 1e-9;

/// How much of each stage the search runs for n modules.
///
/// Up to [`LARGE_FORMATION`] modules every stage runs in full: Nelder-Mead over all n headings
/// (15n + 30 iterations) and swarms of 20 + n particles when the solver choice runs them, random
/// kink starts, and the kink polish of every raw end
/// point and of the best distinct candidates. Above it the memory would be O(n²)
/// (a Nelder-Mead simplex has n + 1 vertices of n headings, a swarm 20 + n particles of n) and the
/// kink polish O(n³), so: each Nelder-Mead start moves a block of [`LARGE_NELDER_MEAD_BLOCK`]
/// headings drawn from its seed, each swarm has [`LARGE_SWARM_PARTICLES`] particles, no random
/// kink starts run, and only the best candidate is kink-polished, only when its gap to the lower
/// bound is open and n ≤ [`KINK_MAX_MODULES`]. Large compact formations are the easy case: their
/// floor is wide and the floor polish reaches the lower bound itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Budget {
    /// Headings each Nelder-Mead start moves.
    pub nelder_mead_block: usize,
    /// Iteration limit of each Nelder-Mead start.
    pub nelder_mead_iterations: u64,
    /// Particles per swarm.
    pub swarm_particles: usize,
    /// Iterations of each swarm.
    pub swarm_iterations: u64,
    /// Whether the large-formation limits apply (n > [`LARGE_FORMATION`]).
    pub large: bool,
    /// Whether random kink-polish starts run (not in a large formation).
    pub kink_starts: bool,
}

impl Budget {
    /// The budget of a formation of `n` modules.
    pub fn for_modules(n: usize) -> Budget {
        let large = n > LARGE_FORMATION;
        let block = if large { LARGE_NELDER_MEAD_BLOCK } else { n };
        Budget {
            nelder_mead_block: block,
            nelder_mead_iterations: 15 * block as u64 + 30,
            swarm_particles: if large { LARGE_SWARM_PARTICLES } else { 20 + n },
            swarm_iterations: 40,
            large,
            kink_starts: !large,
        }
    }
}

/// What the derivative-free searches did (the result file reports it for large formations).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SearchSummary {
    /// The budget the search ran with.
    pub budget: Budget,
    /// Nelder-Mead starts run.
    pub nelder_mead_starts: u64,
    /// Objective evaluations of all Nelder-Mead starts.
    pub nelder_mead_evaluations: u64,
    /// Best raw (unpolished) Nelder-Mead end value of f, if any start ran.
    pub nelder_mead_best: Option<f64>,
    /// Swarms run.
    pub swarms: u64,
    /// Objective evaluations of all swarms.
    pub swarm_evaluations: u64,
    /// Best raw (unpolished) swarm end value of f, if any swarm ran.
    pub swarm_best: Option<f64>,
    /// Kink polishes run (on candidates and from random kink starts).
    pub kink_polishes: u64,
}

impl SearchSummary {
    /// A search with `budget` that has run nothing yet.
    pub fn empty(budget: Budget) -> SearchSummary {
        SearchSummary {
            budget,
            nelder_mead_starts: 0,
            nelder_mead_evaluations: 0,
            nelder_mead_best: None,
            swarms: 0,
            swarm_evaluations: 0,
            swarm_best: None,
            kink_polishes: 0,
        }
    }
}

impl SearchSummary {
    /// The summary of finished tasks given as (origin, search evaluations, raw end value of f).
    pub(super) fn of_candidates(
        candidates: impl Iterator<Item = (Origin, u64, f64)> + Clone,
        budget: Budget,
    ) -> SearchSummary {
        let stats = |origin: Origin| {
            let of = candidates.clone().filter(|c| c.0 == origin);
            let best = of.clone().map(|c| c.2).min_by(f64::total_cmp);
            (of.clone().count() as u64, of.map(|c| c.1).sum(), best)
        };
        let (nm_starts, nm_evals, nm_best) = stats(Origin::NelderMead);
        let (swarms, swarm_evals, swarm_best) = stats(Origin::Pso);
        let kink_starts = candidates.filter(|c| c.0 == Origin::KinkStart);
        SearchSummary {
            nelder_mead_starts: nm_starts,
            nelder_mead_evaluations: nm_evals,
            nelder_mead_best: nm_best,
            swarms,
            swarm_evaluations: swarm_evals,
            swarm_best,
            kink_polishes: kink_starts.count() as u64,
            ..SearchSummary::empty(budget)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_budget_is_full_up_to_the_large_formation_size() {
        let full = Budget::for_modules(LARGE_FORMATION);
        assert!(!full.large);
        assert_eq!(full.nelder_mead_block, LARGE_FORMATION);
        assert_eq!(
            full.nelder_mead_iterations,
            15 * LARGE_FORMATION as u64 + 30
        );
        assert_eq!(full.swarm_particles, 20 + LARGE_FORMATION);
        let large = Budget::for_modules(LARGE_FORMATION + 1);
        assert!(large.large);
        assert_eq!(large.nelder_mead_block, LARGE_NELDER_MEAD_BLOCK);
        assert_eq!(
            large.nelder_mead_iterations,
            15 * LARGE_NELDER_MEAD_BLOCK as u64 + 30
        );
        assert_eq!(large.swarm_particles, LARGE_SWARM_PARTICLES);
        assert_eq!(large.swarm_iterations, full.swarm_iterations);
    }

    #[test]
    fn the_summary_counts_each_solver_and_keeps_its_best_raw_value() {
        let tasks = [
            (Origin::Dual, 0, 1.0),
            (Origin::NelderMead, 10, 7.0),
            (Origin::NelderMead, 12, 5.0),
            (Origin::Pso, 30, 6.0),
            (Origin::KinkStart, 0, 0.5),
            (Origin::KinkStart, 0, 0.7),
        ];
        let s = SearchSummary::of_candidates(tasks.iter().copied(), Budget::for_modules(1000));
        assert_eq!((s.nelder_mead_starts, s.nelder_mead_evaluations), (2, 22));
        assert_eq!(s.nelder_mead_best, Some(5.0));
        assert_eq!(
            (s.swarms, s.swarm_evaluations, s.swarm_best),
            (1, 30, Some(6.0))
        );
        assert_eq!(s.kink_polishes, 2);
        let none = SearchSummary::of_candidates(tasks[..1].iter().copied(), Budget::for_modules(9));
        assert_eq!((none.nelder_mead_best, none.swarm_best), (None, None));
    }
}
