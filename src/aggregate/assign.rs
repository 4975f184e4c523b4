//! Slot assignment: which lone module goes to which slot, minimizing the total straight-line
//! travel distance (the Hungarian method, `pathfinding`'s Kuhn–Munkres, on integer costs).
//!
//! Costs are rounded to whole micrometres (i64) for the exact integer algorithm, so the total is
//! optimal to within n · 0.5 µm of the true optimum; with more modules than slots the extra
//! modules stay where they are.
//!
//! [`assign_slots`] is the assign stage of the pipeline: it takes the placed slots and the
//! modules' start positions and returns the [`SlotPlan`] the approach stage follows.

use crate::math;
use pathfinding::prelude::{kuhn_munkres_min, Matrix};

use super::place::Placement;
use super::world::World;
use super::{AggregateError, SlotAssignment};

/// Integer cost units per metre (1 µm resolution).
pub const COST_SCALE: f64 = 1e6;

/// The optimal assignment: `module_of_slot[s]` is the module sent to slot s.
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    /// Module index for each slot.
    pub module_of_slot: Vec<usize>,
    /// Total travel distance Σ_s cost(s, module_of_slot(s)), m (from the unrounded costs).
    pub total: f64,
}

/// Assigns modules to slots minimizing the sum of `cost[slot][module]` (m, finite, ≥ 0; at least as
/// many modules as slots).
pub fn assign(cost: &[Vec<f64>]) -> Result<Assignment, AggregateError> {
    let slots = cost.len();
    let modules = cost.first().map_or(0, Vec::len);
    if slots == 0 {
        return Ok(Assignment {
            module_of_slot: vec![],
            total: 0.0,
        });
    }
    if modules < slots {
        return Err(AggregateError::TooFewModules { modules, slots });
    }
    // Keep every partial sum far inside i64: n · max cost < 2^62.
    let limit = (1u64 << 62) as f64 / (COST_SCALE * modules.max(slots) as f64);
    let mut rows = Vec::with_capacity(slots);
    for row in cost {
        if row.len() != modules {
            return Err(AggregateError::Internal(
                "cost matrix rows differ in length".into(),
            ));
        }
        let mut r = Vec::with_capacity(modules);
        for &c in row {
            if !(c.is_finite() && (0.0..limit).contains(&c)) {
                return Err(AggregateError::Internal(format!(
                    "travel cost {c} m is not finite, negative or beyond {limit:.3e} m"
                )));
            }
            r.push((c * COST_SCALE).round() as i64);
        }
        rows.push(r);
    }
    let matrix = Matrix::from_rows(rows)
        .map_err(|e| AggregateError::Internal(format!("cost matrix: {e:?}")))?;
    let (_, module_of_slot) = kuhn_munkres_min(&matrix);
    let total = module_of_slot
        .iter()
        .enumerate()
        .map(|(s, &m)| cost[s][m])
        .sum();
    Ok(Assignment {
        module_of_slot,
        total,
    })
}

/// Straight-line distances from every start (m) to every slot (m): `cost[slot][module]`.
pub fn distance_costs(slots: &[[f64; 2]], starts: &[[f64; 2]]) -> Vec<Vec<f64>> {
    slots
        .iter()
        .map(|g| {
            starts
                .iter()
                .map(|s| math::hypot(g[0] - s[0], g[1] - s[1]))
                .collect()
        })
        .collect()
}

/// The assign stage's result: which module fills which slot, and at what travel distance.
#[derive(Debug, Clone, PartialEq)]
pub struct SlotPlan {
    /// Module index for each slot.
    pub module_of_slot: Vec<usize>,
    /// Slot index for each module (None: the module stays where it is).
    pub slot_of_module: Vec<Option<usize>>,
    /// Straight-line distance from every start to every slot, `costs[slot][module]`, m.
    pub costs: Vec<Vec<f64>>,
    /// Total travel distance of the assignment, m.
    pub total: f64,
}

impl SlotPlan {
    /// Straight-line distance module `module_of_slot[s]` travels to slot `s`, m.
    pub fn distance(&self, s: usize) -> f64 {
        self.costs[s][self.module_of_slot[s]]
    }

    /// The assignment as the report lists it, one entry per slot.
    pub fn entries(&self, slot_ids: &[String], ids: &[String]) -> Vec<SlotAssignment> {
        self.module_of_slot
            .iter()
            .enumerate()
            .map(|(s, &m)| SlotAssignment {
                slot: slot_ids[s].clone(),
                module: ids[m].clone(),
                distance: self.distance(s),
            })
            .collect()
    }

    /// The slot id each module fills (None: it stays put), in module order.
    pub fn slot_names(&self, slot_ids: &[String]) -> Vec<Option<String>> {
        self.slot_of_module
            .iter()
            .map(|s| s.map(|s| slot_ids[s].clone()))
            .collect()
    }
}

/// Runs the assign stage: every slot of `placement` gets the module that minimizes the total
/// straight-line travel from the world's current (start) positions.
pub fn assign_slots(world: &World, placement: &Placement) -> Result<SlotPlan, AggregateError> {
    let start_xy: Vec<[f64; 2]> = world.poses.iter().map(|p| [p[0], p[1]]).collect();
    let costs = distance_costs(&placement.slots, &start_xy);
    let assignment = assign(&costs)?;
    let mut slot_of_module = vec![None; world.poses.len()];
    for (s, &m) in assignment.module_of_slot.iter().enumerate() {
        slot_of_module[m] = Some(s);
    }
    Ok(SlotPlan {
        module_of_slot: assignment.module_of_slot,
        slot_of_module,
        costs,
        total: assignment.total,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The smallest total over every injective slot → module map, by enumeration.
    fn brute_force(cost: &[Vec<f64>]) -> f64 {
        fn go(cost: &[Vec<f64>], s: usize, used: &mut Vec<bool>, acc: f64, best: &mut f64) {
            if s == cost.len() {
                *best = best.min(acc);
                return;
            }
            for m in 0..used.len() {
                if !used[m] {
                    used[m] = true;
                    go(cost, s + 1, used, acc + cost[s][m], best);
                    used[m] = false;
                }
            }
        }
        let mut best = f64::INFINITY;
        let mut used = vec![false; cost[0].len()];
        go(cost, 0, &mut used, 0.0, &mut best);
        best
    }

    #[test]
    fn hungarian_matches_brute_force_on_small_cases() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(20230803);
        for case in 0..300 {
            let slots = 1 + case % 6;
            let modules = slots + (case / 6) % 3;
            let pts = |rng: &mut rand::rngs::StdRng, k: usize| -> Vec<[f64; 2]> {
                (0..k)
                    .map(|_| {
                        [
                            rng.random::<f64>() * 2.0 - 1.0,
                            rng.random::<f64>() * 2.0 - 1.0,
                        ]
                    })
                    .collect()
            };
            let g = pts(&mut rng, slots);
            let s = pts(&mut rng, modules);
            let cost = distance_costs(&g, &s);
            let a = assign(&cost).unwrap();
            // A valid injective assignment ...
            let mut seen = vec![false; modules];
            for &m in &a.module_of_slot {
                assert!(!seen[m], "module {m} used twice");
                seen[m] = true;
            }
            // ... whose total is the optimum, up to the µm rounding of each cost.
            let best = brute_force(&cost);
            assert!(
                a.total <= best + slots as f64 * 1e-6,
                "case {case}: {} vs {best}",
                a.total
            );
        }
    }

    #[test]
    fn fewer_modules_than_slots_is_an_error() {
        let cost = distance_costs(&[[0.0, 0.0], [1.0, 0.0]], &[[0.0, 1.0]]);
        assert!(matches!(
            assign(&cost),
            Err(AggregateError::TooFewModules {
                modules: 1,
                slots: 2
            })
        ));
    }
}
