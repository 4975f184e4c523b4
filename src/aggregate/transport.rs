//! The transport stage: the assembled structure, its wheels at the reoriented headings, carries
//! the caged object along the trajectory under the structure controller and the payload model
//! ([`crate::sim::simulate`], [`crate::sim::payload_response`]). Every simulated step is replayed
//! into the world (each module rigidly at its slot, the object at the structure origin), so the
//! clearances are measured and the frames recorded as in the other stages. Under the dynamic
//! model ([`super::transport_dynamic`]) the object's replayed pose is its physics body's.

use super::assign::SlotPlan;
use super::cage::CageReport;
use super::reorient::Reorientation;
use super::timeline::Phase;
use super::transport_dynamic::run_dynamic;
use super::world::World;
use super::{AggregateError, AggregateSettings, Stage, TransportPhysics, TransportReport};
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
/// rigidly at its slot with its wheel at `headings` (rad, structure frame), one frame a step;
/// the object at `object[k]` (world) when given, else at the structure origin.
fn replay(
    world: &mut World,
    plan: &SlotPlan,
    headings: &[f64],
    trace: &SimTrace,
    object: Option<&[[f64; 3]]>,
) {
    let rel = world.formation.positions();
    let start = world.t;
    for k in 0..trace.t.len() {
        let p = trace.pose[k];
        for (s, &m) in plan.module_of_slot.iter().enumerate() {
            let [x, y] = crate::kinematics::structure_point_to_world(p, rel[s]);
            world.poses[m] = [x, y, headings[s] + p[2]];
        }
        world.t = start + trace.t[k];
        if k > 0 {
            world.steps += 1;
        }
        world.object_pose = object.and_then(|o| o.get(k).copied()).unwrap_or(p);
        world.record(Phase::Transport, None);
    }
}

/// Runs the transport stage with the structure of `plan` and `reoriented` headings; `cage` is
/// the placement's caging check (its inner clearance radius is the dynamic model's escape
/// distance).
pub fn transport(
    world: &mut World,
    plan: &SlotPlan,
    reoriented: &Reorientation,
    cage: &CageReport,
) -> Result<Transport, AggregateError> {
    let (formation, trajectory) = (world.formation, world.trajectory);
    let structure = Structure::new(
        &formation.positions(),
        &reoriented.headings,
        formation.wheel_radius,
    )?
    .with_body(Some(crate::sim::StructureBody::of(formation)));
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
    let (sim, trace, object, physics) = match world.settings.model.dynamic_settings() {
        None => {
            let (sim, trace) = crate::sim::simulate(&structure, trajectory, &config)?;
            let trace =
                trace.ok_or_else(|| AggregateError::Internal("no transport trace".into()))?;
            (sim, trace, None, None)
        }
        Some(model) => {
            let config = SimSettings {
                payload_mass: 0.0,
                model: world.settings.model.clone(),
                ..config
            };
            let run = run_dynamic(
                &structure,
                trajectory,
                &config,
                model,
                (world.object, world.settings),
                cage.inner_clearance_radius,
            )?;
            (run.report, run.trace, Some(run.object), Some(run.physics))
        }
    };
    let start = world.t;
    if physics.is_some() {
        world.clearance.contact_tolerance = super::CONTACT_TOLERANCE;
    }
    replay(world, plan, &reoriented.headings, &trace, object.as_deref());
    world.clearance.contact_tolerance = 0.0;
    let physics = physics.map(|p| TransportPhysics {
        contact_penetration: world.clearance.deepest_contact,
        ..p
    });
    world.close_stage(Stage::Transport, start + sim.duration);
    Ok(Transport {
        report: TransportReport {
            trajectory: trajectory.to_string(),
            payload_mass,
            duration: sim.duration,
            rms_error: sim.rms_error,
            max_error: sim.max_error,
            final_error: sim.final_error,
            energy: sim.energy,
            max_wheel_speed: sim.max_wheel_speed,
            saturated_fraction: sim.saturated_fraction,
            physics,
        },
        objective: evaluation.objective,
        cond: evaluation.cond,
    })
}
