//! The heading problem as an argmin cost function (the solvers never see the formation).

use std::sync::atomic::{AtomicU64, Ordering};

use argmin::core::{CostFunction, Error};

use crate::objective::Objective;

/// f(θ) for argmin solvers: finite penalty for rank loss, evaluations counted.
pub struct HeadingCost<'a> {
    objective: &'a Objective,
    evaluations: &'a AtomicU64,
}

impl<'a> HeadingCost<'a> {
    /// Wraps an objective; every evaluation increments `evaluations`.
    pub fn new(objective: &'a Objective, evaluations: &'a AtomicU64) -> Self {
        HeadingCost {
            objective,
            evaluations,
        }
    }
}

impl CostFunction for HeadingCost<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, theta: &Self::Param) -> Result<f64, Error> {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        Ok(self.objective.penalized(theta))
    }

    /// Every parameter's cost in one batch ([`Objective::penalized_values`]: the bits of
    /// [`HeadingCost::cost`] one by one), counted; argmin's particle swarm hands over its
    /// whole swarm this way.
    fn bulk_cost<P>(&self, params: &[P]) -> Result<Vec<f64>, Error>
    where
        P: std::borrow::Borrow<Self::Param> + argmin::core::SyncAlias,
        f64: argmin::core::SendAlias,
        Self: argmin::core::SyncAlias,
    {
        self.evaluations
            .fetch_add(params.len() as u64, Ordering::Relaxed);
        let thetas: Vec<&[f64]> = params.iter().map(|p| p.borrow().as_slice()).collect();
        let mut costs = vec![0.0; thetas.len()];
        self.objective.penalized_values(&thetas, &mut costs);
        Ok(costs)
    }
}

/// f over a block of headings for argmin solvers: the other headings stay at a base vector.
///
/// A parameter is the block's headings in the block's order; the cost is f of the base vector
/// with them put in ([`RANK_PENALTY`](crate::objective::RANK_PENALTY) for rank loss), counted.
pub struct BlockCost<'a> {
    objective: &'a Objective,
    base: Vec<f64>,
    block: &'a [usize],
    evaluations: &'a AtomicU64,
}

impl<'a> BlockCost<'a> {
    /// Moves the headings `block` (module indices) of `base` (radians); every evaluation
    /// increments `evaluations`.
    pub fn new(
        objective: &'a Objective,
        base: &[f64],
        block: &'a [usize],
        evaluations: &'a AtomicU64,
    ) -> Self {
        BlockCost {
            objective,
            base: base.to_vec(),
            block,
            evaluations,
        }
    }
}

impl CostFunction for BlockCost<'_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, block_theta: &Self::Param) -> Result<f64, Error> {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        let mut theta = self.base.clone();
        for (&i, &t) in self.block.iter().zip(block_theta) {
            theta[i] = t;
        }
        Ok(self.objective.penalized(&theta))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_bulk_cost_is_each_cost_bit_for_bit_and_counted() {
        let pos = [
            [0.0, 0.0],
            [0.1, 0.0],
            [0.0, 0.1],
            [0.1, 0.1],
            [0.2, 0.0],
            [0.2, 0.1],
        ];
        let obj = Objective::new(&pos, 0.028);
        let counter = AtomicU64::new(0);
        let cost = HeadingCost::new(&obj, &counter);
        // Random headings, a rank-deficient vector (all parallel) and a NaN, 11 in all.
        let mut params: Vec<Vec<f64>> = (0..9)
            .map(|k| {
                (0..6)
                    .map(|i| ((k * 6 + i) as f64 * 0.618_034).fract() * 3.1)
                    .collect()
            })
            .collect();
        params.push(vec![0.4; 6]);
        params.push(vec![0.1, f64::NAN, 0.3, 0.4, 0.5, 0.6]);
        let bulk = cost.bulk_cost(&params).unwrap();
        assert_eq!(counter.load(Ordering::Relaxed), 11);
        let single: Vec<f64> = params.iter().map(|p| cost.cost(p).unwrap()).collect();
        assert_eq!(
            bulk.iter().map(|c| c.to_bits()).collect::<Vec<_>>(),
            single.iter().map(|c| c.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(bulk[9], crate::objective::RANK_PENALTY);
        assert_eq!(bulk[10], crate::objective::RANK_PENALTY);
        assert_eq!(counter.load(Ordering::Relaxed), 22);
    }

    #[test]
    fn a_block_cost_is_f_of_the_base_with_the_block_put_in() {
        let pos = [[0.0, 0.0], [0.1, 0.0], [0.0, 0.1], [0.1, 0.1], [0.2, 0.0]];
        let obj = Objective::new(&pos, 0.028);
        let base = [0.1, 0.7, 1.3, 2.0, 2.9];
        let block = [1, 3];
        let counter = AtomicU64::new(0);
        let cost = BlockCost::new(&obj, &base, &block, &counter);
        let got = cost.cost(&vec![0.4, 1.1]).unwrap();
        let want = obj.penalized(&[0.1, 0.4, 1.3, 1.1, 2.9]);
        assert_eq!(got, want);
        assert_ne!(got, obj.penalized(&base));
        assert_eq!(counter.load(Ordering::Relaxed), 1);
    }
}
