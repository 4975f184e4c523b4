//! The reorient stage: with the structure assembled, every wheel turns on the spot, all at once,
//! to its optimized heading or that plus π, whichever is nearer (a wheel turned by π gives the
//! same row of M up to its sign, so the structure is just as good). The bases do not move; the
//! stage measures how far they drift and how far the wheels end from their targets.

use super::assign::SlotPlan;
use super::place::Placement;
use super::plan::ApproachPlan;
use super::timeline::Phase;
use super::world::World;
use super::{Stage, SETTLE_TIME};
use crate::control::module::ModuleReference;
use crate::math;
use crate::sim::ModuleSim;
use crate::trajectory::wrap_angle;

/// What the reorient stage reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Reorientation {
    /// Wheel headings of the assembled structure, rad, structure frame (the placement's, some
    /// turned by π).
    pub headings: Vec<f64>,
    /// Largest base motion during the stage, m.
    pub base_motion: f64,
    /// Largest wheel heading error left at the end of the stage, rad.
    pub residual: f64,
}

/// The turn of one wheel from `th` (rad, world) to `want` or `want + π` (rad, world), whichever
/// is nearer: the target heading (world) and whether it is the turned one.
fn nearest_axis(th: f64, want: f64) -> (f64, bool) {
    let a = wrap_angle(want - th);
    let b = wrap_angle(want + std::f64::consts::PI - th);
    if a.abs() <= b.abs() {
        (th + a, false)
    } else {
        (th + b, true)
    }
}

/// Runs the reorient stage on the assembled structure of `placement` and `plan`.
pub fn reorient(world: &mut World, placement: &Placement, plan: &SlotPlan) -> Reorientation {
    let n_slots = plan.module_of_slot.len();
    let mut targets = vec![0.0; n_slots];
    let mut headings = vec![0.0; n_slots];
    let mut sims: Vec<(usize, ModuleSim, ApproachPlan)> = Vec::with_capacity(n_slots);
    for (s, &m) in plan.module_of_slot.iter().enumerate() {
        let th = world.poses[m][2];
        let (target, turned) = nearest_axis(th, placement.headings[s] + placement.origin[2]);
        targets[s] = target;
        headings[s] = if turned {
            placement.headings[s] + std::f64::consts::PI
        } else {
            placement.headings[s]
        };
        let at = [world.poses[m][0], world.poses[m][1]];
        let sim = ModuleSim::new(
            world.poses[m],
            world.settings.controller,
            world.delay_steps(),
        );
        sims.push((m, sim, ApproachPlan::turn(at, th, target)));
    }
    let dt = world.settings.dt;
    let longest = sims.iter().map(|x| x.2.duration()).fold(0.0, f64::max);
    let n_steps = ((longest + SETTLE_TIME) / dt).ceil() as usize;
    let base = world.poses.clone();
    let start = world.t;
    let mut base_motion = 0.0f64;
    for k in 0..n_steps {
        let local = k as f64 * dt;
        for (m, sim, turn) in sims.iter_mut() {
            sim.step(&turn.at(local), dt);
            let p = sim.pose();
            world.poses[*m] = p;
            base_motion = base_motion.max(math::hypot(p[0] - base[*m][0], p[1] - base[*m][1]));
        }
        world.t = start + (k + 1) as f64 * dt;
        world.steps += 1;
        world.record(Phase::Reorient, None);
    }
    let mut residual = 0.0f64;
    for (s, &m) in plan.module_of_slot.iter().enumerate() {
        residual = residual.max(wrap_angle(world.poses[m][2] - targets[s]).abs());
        world.poses[m][2] = targets[s];
    }
    world.close_stage(Stage::Reorient, world.t);
    Reorientation {
        headings,
        base_motion,
        residual,
    }
}
