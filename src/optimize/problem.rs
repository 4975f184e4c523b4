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
}
