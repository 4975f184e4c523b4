//! The optimizer's entry point: a canonical module order, so the result cannot depend on the
//! order in which a formation file lists its modules.
//!
//! The search itself ([`super::search`]) is deterministic for a given input, but its random starts,
//! its tangential start and its reductions visit the modules by index, so listing the same modules
//! in another order can end in another local optimum. [`optimize`] therefore sorts the modules by
//! position (x, then y, compared with `f64::total_cmp`; positions are distinct in any validated
//! formation), optimizes in that order and maps the headings back to the caller's order. Two
//! formations that differ only by module order get bit-identical headings (permuted) and
//! objective, by construction (docs/design.md#symmetries).

use super::{search, OptimizeSettings, Solution};
use crate::objective::Objective;

/// The canonical order of `positions` (metres): `order[k]` is the caller's index of the k-th
/// module in position order (x, then y, then the caller's index for exact ties).
pub fn canonical_order(positions: &[[f64; 2]]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..positions.len()).collect();
    order.sort_by(|&a, &b| {
        let (p, q) = (positions[a], positions[b]);
        p[0].total_cmp(&q[0])
            .then(p[1].total_cmp(&q[1]))
            .then(a.cmp(&b))
    });
    order
}

/// Finds optimal wheel headings for `objective` (see the module docs of [`crate::optimize`]);
/// `headings[i]` is module i's heading in the caller's order, whatever that order is.
pub fn optimize(objective: &Objective, options: &OptimizeSettings) -> Solution {
    let positions = objective.positions();
    let order = canonical_order(&positions);
    if order.iter().enumerate().all(|(k, &i)| k == i) {
        return search(objective, options);
    }
    let mut solution = search(&objective.reordered(&order), options);
    let mut headings = vec![0.0; order.len()];
    for (k, &i) in order.iter().enumerate() {
        headings[i] = solution.headings[k];
    }
    solution.headings = headings;
    solution
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn canonical_order_sorts_by_x_then_y() {
        let p = [[0.1, 0.0], [0.0, 0.1], [0.0, 0.0], [0.1, -0.1]];
        assert_eq!(canonical_order(&p), vec![2, 1, 3, 0]);
    }

    #[test]
    fn a_shuffled_formation_gets_the_same_headings_bit_for_bit() {
        // A 3×4 grid seen from a far origin (1 km away), listed in two orders.
        let grid: Vec<[f64; 2]> = (0..12)
            .map(|k| [0.1 * (k % 4) as f64 - 1000.0, 0.1 * (k / 4) as f64 - 1000.0])
            .collect();
        let perm = [7, 2, 11, 0, 5, 9, 1, 4, 10, 3, 8, 6];
        let shuffled: Vec<[f64; 2]> = perm.iter().map(|&i| grid[i]).collect();
        let options = OptimizeSettings {
            starts: 2,
            threads: 1,
            ..OptimizeSettings::default()
        };
        let a = optimize(&Objective::new(&grid, 0.028), &options);
        let b = optimize(&Objective::new(&shuffled, 0.028), &options);
        assert_eq!(a.objective.to_bits(), b.objective.to_bits());
        for (k, &i) in perm.iter().enumerate() {
            assert_eq!(
                a.headings[i].to_bits(),
                b.headings[k].to_bits(),
                "module {i}"
            );
        }
    }

    #[test]
    fn the_sigma_weight_survives_the_canonical_order() {
        // Listed out of order, so the search runs on the reordered objective.
        let shape = [[0.1, 0.0], [0.0, 0.0], [0.0, 0.1], [0.1, 0.1], [0.2, 0.0]];
        let options = OptimizeSettings {
            starts: 2,
            threads: 1,
            ..OptimizeSettings::default()
        };
        let weighted = Objective::new(&shape, 0.028)
            .with_sigma_weight(1e-3)
            .unwrap();
        let s = optimize(&weighted, &options);
        assert_eq!(s.sigma_weight, 1e-3);
        assert_eq!(s.lower_bound.to_bits(), weighted.lower_bound().to_bits());
        let f = weighted.value(&s.headings);
        assert!(
            (s.objective - f).abs() <= 1e-9 * f,
            "{} vs {f}",
            s.objective
        );
    }
}
