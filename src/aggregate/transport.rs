//! The transport stage: the assembled structure, its wheels at the reoriented headings, carries
//! the caged object along the trajectory under the structure controller and the payload model
//! ([`crate::sim::simulate`], [`crate::sim::payload_response`]). Every simulated step is replayed
//! into the world (each module rigidly at its slot, the object at the structure origin), so the
//! clearances are measured and the frames recorded as in the other stages.

use super::assign::SlotPlan;
use super::reorient::Reorientation;
use super::timeline::Phase;
use super::world::World;
use super::{AggregateError, AggregateSettings, Stage, TransportReport};
use crate::sim::{SimSettings, SimTrace, Structure};

/// What the transport stage reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Transport {
    /// Tracking and energy.
    pub report: TransportReport,
    /// f = cond(M) + σ_max² of the structure's headings.
    pub objective: f64,
    /// cond(M) of the structure's headings.
    pub cond: f64,
}

/// Replays the simulated `trace` into the world from its current time: every module of `plan`
/// rigidly at its slot with its wheel at `headings` (rad, structure frame), one frame a step.
fn replay(world: &mut World, plan: &SlotPlan, headings: &[f64], trace: &SimTrace) {
    let rel = world.formation.positions();
    let start = world.t;
    for k in 0..trace.t.len() {
        let p = trace.pose[k];
        let (sn, cs) = p[2].sin_cos();
        for (s, &m) in plan.module_of_slot.iter().enumerate() {
            let r = rel[s];
            world.poses[m] = [
                p[0] + cs * r[0] - sn * r[1],
                p[1] + sn * r[0] + cs * r[1],
                headings[s] + p[2],
            ];
        }
        world.t = start + trace.t[k];
        if k > 0 {
            world.steps += 1;
        }
        world.object_pose = p;
        world.record(Phase::Transport, None);
    }
}

/// Runs the transport stage with the structure of `plan` and `reoriented` headings.
pub fn transport(
    world: &mut World,
    plan: &SlotPlan,
    reoriented: &Reorientation,
) -> Result<Transport, AggregateError> {
    let (formation, trajectory) = (world.formation, world.trajectory);
    let structure = Structure::new(
        &formation.positions(),
        &reoriented.headings,
        formation.wheel_radius,
    )?;
    let evaluation = *structure.evaluation();
    let &AggregateSettings {
        dt,
        delay,
        payload_mass,
        seed,
        transport_duration,
        ..
    } = world.settings;
    let config = SimSettings {
        duration: transport_duration.unwrap_or_else(|| trajectory.default_duration()),
        dt,
        delay,
        payload_mass,
        seed,
        record: true,
        ..SimSettings::default()
    };
    let (sim, trace) = crate::sim::simulate(&structure, trajectory, &config)?;
    let trace = trace.ok_or_else(|| AggregateError::Internal("no transport trace".into()))?;
    let start = world.t;
    replay(world, plan, &reoriented.headings, &trace);
    world.close_stage(Stage::Transport, start + sim.duration);
    Ok(Transport {
        report: TransportReport {
            trajectory: trajectory.to_string(),
            payload_mass,
            duration: sim.duration,
            rms_error: sim.rms_error.into(),
            max_error: sim.max_error.into(),
            final_error: sim.final_error.into(),
            energy: sim.energy,
            max_wheel_speed: sim.max_wheel_speed,
            saturated_fraction: sim.saturated_fraction,
        },
        objective: evaluation.objective,
        cond: evaluation.cond,
    })
}
