//! The structure run on the kinematic plant with an exact measurement and no time series (the
//! energy check's quick and full levels, report-only simulations) in one loop, for one structure
//! or several in step (the energy check's optimum and baseline read each reference sample once).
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

/// The settings of a run besides its structure and reference: the schedule (noise off), the
/// start pose (m, m, rad), the payload (kg), the gains and the wheels' limit.
pub(super) struct Run<'a> {
    /// The schedule (steps, dt, delay; its noise is not read: the measurement is exact).
    pub plan: &'a RunPlan,
    /// The initial pose (m, m, rad).
    pub start: [f64; 3],
    /// The payload mass, kg.
    pub payload_mass: f64,
    /// The controller gains.
    pub gains: PiGains,
    /// The wheels' limit.
    pub saturation: Saturation,
}

/// The reference's pose (m, m, rad) and velocity (m/s, m/s, rad/s) at one step.
pub(super) type Reading = ([f64; 3], [f64; 3]);

impl Run<'_> {
    /// Runs every one of `structures` (the same wheel count) under these settings, all in step
    /// (each step's reference read once for all); `reference(k)` is the reference at the start of
    /// step k (k = N: at the end). Returns each one's engine summary and energy account.
    pub(super) fn run(
        &self,
        structures: &[&Structure],
        reference: impl FnMut(usize) -> Reading,
    ) -> Vec<(RunSummary, EnergyAccount)> {
        let Some(n) = structures.first().map(|s| s.len()) else {
            return Vec::new();
        };
        assert!(structures.iter().all(|s| s.len() == n), "one wheel count");
        // Two runs without delay or limit (the quick energy check's): in the lanes of one loop.
        if let [a, b] = structures {
            if self.plan.delay_steps == 0 && self.saturation == Saturation::Off {
                return self.pair(a, b, reference).into();
            }
        }
        // Up to 8 wheels the loop is compiled for the wheel count: the per-wheel sums unrolled,
        // the same operations in the same order.
        match n {
            3 => self.fixed::<3>(structures, reference),
            4 => self.fixed::<4>(structures, reference),
            5 => self.fixed::<5>(structures, reference),
            6 => self.fixed::<6>(structures, reference),
            7 => self.fixed::<7>(structures, reference),
            8 => self.fixed::<8>(structures, reference),
            _ => {
                let loops = structures
                    .iter()
                    .map(|s| Loop::new(self, s, s.rows(), s.pinv(), vec![0.0; n]))
                    .collect();
                self.steps(loops, reference)
            }
        }
    }

    /// The runs with M and M⁺ in arrays of `N` wheels (`N` = the structures' wheel count).
    fn fixed<const N: usize>(
        &self,
        structures: &[&Structure],
        reference: impl FnMut(usize) -> Reading,
    ) -> Vec<(RunSummary, EnergyAccount)> {
        let loops = structures
            .iter()
            .map(|s| {
                let rows: [[f64; 3]; N] = s.rows().try_into().expect("N wheels");
                let pinv: [[f64; 3]; N] = s.pinv().try_into().expect("N wheels");
                Loop::new(self, s, rows, pinv, [0.0; N])
            })
            .collect();
        self.steps(loops, reference)
    }

    /// Steps every loop through the schedule, then closes them.
    #[inline(always)]
    fn steps<R: AsRef<[[f64; 3]]>, C: AsRef<[f64]> + AsMut<[f64]>>(
        &self,
        mut loops: Vec<Loop<'_, R, C>>,
        mut reference: impl FnMut(usize) -> Reading,
    ) -> Vec<(RunSummary, EnergyAccount)> {
        let (plan, saturation) = (self.plan, &self.saturation);
        for k in 0..plan.steps {
            let r = reference(k);
            for l in &mut loops {
                l.step(k, r, plan.dt, saturation);
            }
        }
        let (end, _) = reference(plan.steps);
        loops.into_iter().map(|l| l.finish(plan, end)).collect()
    }
}

/// One structure's run state: M's rows and M⁺'s columns (`R`), the command buffer (`C`), the
/// controller, the plant, the delay line and the figures so far.
struct Loop<'a, R, C> {
    rows: R,
    pinv: R,
    command: C,
    law: StructureController,
    plant: KinematicPlant<'a>,
    account: EnergyAccount,
    errors: ErrorStats,
    delay: Option<DelayLine>,
    saturated_steps: usize,
}

impl<'a, R: AsRef<[[f64; 3]]>, C: AsRef<[f64]> + AsMut<[f64]>> Loop<'a, R, C> {
    /// The start of `structure`'s run under `run`.
    fn new(run: &Run<'_>, structure: &'a Structure, rows: R, pinv: R, command: C) -> Self {
        let plan = run.plan;
        let n = structure.len();
        Loop {
            rows,
            pinv,
            command,
            law: StructureController::new(run.gains),
            plant: KinematicPlant::new(structure, run.start, run.payload_mass),
            account: EnergyAccount::new(structure.sigma_max_sq(), structure.evaluation().cond),
            errors: ErrorStats::new(plan.window_start),
            delay: (plan.delay_steps > 0).then(|| DelayLine::new(n, plan.delay_steps)),
            saturated_steps: 0,
        }
    }

    /// Step k of `dt` (s) with the reference reading `r` at its start.
    #[inline(always)]
    fn step(&mut self, k: usize, r: Reading, dt: f64, saturation: &Saturation) {
        let (r_pose, r_velocity) = r;
        let pose = self.plant.pose();
        let error = pose_error(r_pose, pose);
        self.errors.add(k, error);
        let turn = math::sin_cos(pose[2]);
        let v = self.law.command_of_error(r_velocity, error, turn, dt);
        let command = self.command.as_mut();
        wheel_speeds_of(self.rows.as_ref(), v, command);
        let saturated = saturation.apply(command);
        let applied = match &mut self.delay {
            Some(line) => line.push(command, saturated),
            None => Some(Applied {
                values: command,
                saturated,
            }),
        };
        let values = applied.map(|a| a.values);
        self.saturated_steps += usize::from(applied.is_some_and(|a| a.saturated));
        let twist = values.map_or([0.0; 3], |omega| twist_of(self.pinv.as_ref(), omega));
        let power = power_of(values);
        self.plant.follow(twist, dt, turn);
        self.account.add(twist, power, values.unwrap_or(&[]), dt);
    }

    /// The summary of the run of `plan` whose reference ends at pose `end` (m, m, rad).
    fn finish(self, plan: &RunPlan, end: [f64; 3]) -> (RunSummary, EnergyAccount) {
        let summary = RunSummary {
            steps: plan.steps,
            dt: plan.dt,
            delay_steps: plan.delay_steps,
            errors: self.errors.finish(pose_error(end, self.plant.pose())),
            saturated_steps: self.saturated_steps,
        };
        (summary, self.account)
    }
}
