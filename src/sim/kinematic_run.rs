//! The structure run on the kinematic plant with an exact measurement and no time series (the
//! energy check's quick and full levels, report-only simulations) in one loop.
//!
//! It does what [`super::engine::run`] does with the structure controller and
//! [`KinematicPlant`] — the same operations on the same values in the same order, so the same
//! report bit for bit (the tests compare the two) — without what that case does not need: the
//! measured pose is the true one, so the tracking error the statistics keep is the controller's
//! error too, and sin ψ, cos ψ of the heading serve both the controller's world → structure
//! rotation and the plant's integration; no step record is filled and no command is copied when
//! there is no delay.

use super::energy::EnergyAccount;
use super::engine::{Plant, RunPlan, RunSummary};
use super::plant::KinematicPlant;
use super::signals::{Applied, DelayLine, Saturation};
use super::stats::{pose_error, ErrorStats};
use super::Structure;
use crate::control::{PiGains, StructureController};
use crate::math;
use crate::trajectory::Sample;

/// Runs `plan` (noise off) for `structure` from `start` (m, m, rad) under `gains`, the
/// `saturation` and a payload of `payload_mass` kg; `reference(k)` is the reference at the
/// start of step k (k = N: at the end). Returns the engine's summary and the energy account.
pub(super) fn run(
    plan: &RunPlan,
    structure: &Structure,
    start: [f64; 3],
    payload_mass: f64,
    gains: PiGains,
    saturation: Saturation,
    mut reference: impl FnMut(usize) -> Sample,
) -> (RunSummary, EnergyAccount) {
    let dt = plan.dt;
    let mut law = StructureController::new(gains);
    let mut plant = KinematicPlant::new(structure, start, payload_mass);
    let mut account = EnergyAccount::new(structure.sigma_max_sq(), structure.evaluation().cond);
    let mut errors = ErrorStats::new(plan.window_start);
    let mut command = vec![0.0; structure.len()];
    let mut delay =
        (plan.delay_steps > 0).then(|| DelayLine::new(structure.len(), plan.delay_steps));
    let mut saturated_steps = 0usize;
    for k in 0..plan.steps {
        let r = reference(k);
        let pose = plant.pose();
        let error = pose_error(r.pose, pose);
        errors.add(k, error);
        let turn = math::sin_cos(pose[2]);
        let v = law.command_of_error(r.velocity, error, turn, dt);
        structure.wheel_speeds(v, &mut command);
        let saturated = saturation.apply(&mut command);
        let applied = match &mut delay {
            Some(line) => line.push(&command, saturated),
            None => Some(Applied {
                values: &command,
                saturated,
            }),
        };
        let values = applied.map(|a| a.values);
        saturated_steps += usize::from(applied.is_some_and(|a| a.saturated));
        let (twist, power) = plant.advance(values, dt, turn);
        account.add(twist, power, values.unwrap_or(&[]), dt);
    }
    let end = reference(plan.steps);
    let summary = RunSummary {
        steps: plan.steps,
        dt,
        delay_steps: plan.delay_steps,
        errors: errors.finish(pose_error(end.pose, plant.pose())),
        saturated_steps,
    };
    (summary, account)
}
