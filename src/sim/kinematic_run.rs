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
use super::plant::{power_of, KinematicPlant};
use super::signals::{Applied, DelayLine, Saturation};
use super::stats::{pose_error, ErrorStats};
use super::structure::{twist_of, wheel_speeds_of};
use super::Structure;
use crate::control::{PiGains, StructureController};
use crate::math;

/// Runs `plan` (noise off) for `structure` from `start` (m, m, rad) under `gains`, the
/// `saturation` and a payload of `payload_mass` kg; `reference(k)` is the reference's pose and
/// velocity at the start of step k (k = N: at the end). Returns the engine's summary and the energy account.
pub(super) fn run(
    plan: &RunPlan,
    structure: &Structure,
    start: [f64; 3],
    payload_mass: f64,
    gains: PiGains,
    saturation: Saturation,
    reference: impl FnMut(usize) -> Reading,
) -> (RunSummary, EnergyAccount) {
    let run = Run {
        plan,
        structure,
        start,
        payload_mass,
        gains,
        saturation,
    };
    // Up to 8 wheels the loop is compiled for the wheel count: the per-wheel sums unrolled, the
    // same operations in the same order.
    match structure.len() {
        3 => run.fixed::<3>(reference),
        4 => run.fixed::<4>(reference),
        5 => run.fixed::<5>(reference),
        6 => run.fixed::<6>(reference),
        7 => run.fixed::<7>(reference),
        8 => run.fixed::<8>(reference),
        n => run.steps(
            structure.rows(),
            structure.pinv(),
            vec![0.0; n].as_mut_slice(),
            reference,
        ),
    }
}

/// The reference's pose (m, m, rad) and velocity (m/s, m/s, rad/s) at one step.
pub(super) type Reading = ([f64; 3], [f64; 3]);

/// What a run is given besides its reference.
struct Run<'a> {
    plan: &'a RunPlan,
    structure: &'a Structure,
    start: [f64; 3],
    payload_mass: f64,
    gains: PiGains,
    saturation: Saturation,
}

impl Run<'_> {
    /// The run with M and M⁺ in arrays of `N` wheels (`N` = the structure's wheel count).
    fn fixed<const N: usize>(
        &self,
        reference: impl FnMut(usize) -> Reading,
    ) -> (RunSummary, EnergyAccount) {
        let rows: [[f64; 3]; N] = self.structure.rows().try_into().expect("N wheels");
        let pinv: [[f64; 3]; N] = self.structure.pinv().try_into().expect("N wheels");
        self.steps(&rows, &pinv, &mut [0.0; N], reference)
    }

    /// The loop, for the rows of M (`rows`), the columns of M⁺ (`pinv`) and a command buffer of
    /// one value per wheel.
    #[inline(always)]
    fn steps(
        &self,
        rows: &[[f64; 3]],
        pinv: &[[f64; 3]],
        command: &mut [f64],
        mut reference: impl FnMut(usize) -> Reading,
    ) -> (RunSummary, EnergyAccount) {
        let (plan, structure, dt) = (self.plan, self.structure, self.plan.dt);
        let mut law = StructureController::new(self.gains);
        let mut plant = KinematicPlant::new(structure, self.start, self.payload_mass);
        let mut account = EnergyAccount::new(structure.sigma_max_sq(), structure.evaluation().cond);
        let mut errors = ErrorStats::new(plan.window_start);
        let mut delay =
            (plan.delay_steps > 0).then(|| DelayLine::new(command.len(), plan.delay_steps));
        let mut saturated_steps = 0usize;
        for k in 0..plan.steps {
            let (r_pose, r_velocity) = reference(k);
            let pose = plant.pose();
            let error = pose_error(r_pose, pose);
            errors.add(k, error);
            let turn = math::sin_cos(pose[2]);
            let v = law.command_of_error(r_velocity, error, turn, dt);
            wheel_speeds_of(rows, v, command);
            let saturated = self.saturation.apply(command);
            let applied = match &mut delay {
                Some(line) => line.push(command, saturated),
                None => Some(Applied {
                    values: command,
                    saturated,
                }),
            };
            let values = applied.map(|a| a.values);
            saturated_steps += usize::from(applied.is_some_and(|a| a.saturated));
            let twist = values.map_or([0.0; 3], |omega| twist_of(pinv, omega));
            let power = power_of(values);
            plant.follow(twist, dt, turn);
            account.add(twist, power, values.unwrap_or(&[]), dt);
        }
        let (end, _) = reference(plan.steps);
        let summary = RunSummary {
            steps: plan.steps,
            dt,
            delay_steps: plan.delay_steps,
            errors: errors.finish(pose_error(end, plant.pose())),
            saturated_steps,
        };
        (summary, account)
    }
}
