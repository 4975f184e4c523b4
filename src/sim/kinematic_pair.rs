//! Two structures' kinematic runs in the lanes of one loop: the energy check's optimum and
//! baseline, which read the same reference at every step. Each lane does the operations
//! [`super::kinematic_run`]'s loop does for its structure, in the same order (IEEE operations per
//! lane, [`crate::math::pair`]'s sine and cosine with the one-value function's bits), so each
//! structure's report is the same bit for bit (the tests compare the two loops); one step then
//! costs about what one structure's step did, since the two dependency chains share each
//! instruction instead of queueing one behind the other.
//!
//! It covers the runs without a command delay and without saturation (the quick check);
//! [`super::kinematic_run::Run::run`] sends the others to the one-structure loop.

// The per-coordinate updates read best with the indices the scalar loop's code uses.
#![allow(clippy::needless_range_loop)]

use super::energy::EnergyAccount;
use super::engine::RunSummary;
use super::kinematic_run::{Reading, Run};
use super::plant::KinematicPlant;
use super::stats::{peak_magnitude, pose_error, ErrorStats};
use super::Structure;
use crate::math::pair::{self, F2};
use crate::trajectory::wrap_angle;

/// Both lanes' state: M's rows and M⁺'s columns (`R`, per wheel the three entries of both
/// structures), the command buffer (`C`), the plant, the controller's integrator, the statistics
/// and the energy account.
struct Pair<R, C> {
    rows: R,
    pinv: R,
    command: C,
    pose: [F2; 3],
    body: [F2; 3],
    blend: F2,
    eta: F2,
    integral: [F2; 3],
    count: usize,
    sum_sq: [F2; 3],
    peak: [F2; 3],
    initial: [F2; 3],
    sigma_max_sq: F2,
    tolerance: F2,
    energy: F2,
    min_slack: F2,
    min_relative_slack: F2,
    violations: [usize; 2],
    max_wheel_speed: F2,
}

/// The lanes (a, b) of two per-wheel tables.
fn lanes<'a>(a: &'a [[f64; 3]], b: &'a [[f64; 3]]) -> impl Iterator<Item = [F2; 3]> + 'a {
    a.iter()
        .zip(b)
        .map(|(x, y)| [0, 1, 2].map(|c| F2([x[c], y[c]])))
}

impl Run<'_> {
    /// The runs of `a` and `b` (the same wheel count; no delay, no saturation) in the two lanes
    /// of one loop; `reference(k)` is the reference at the start of step k (k = N: at the end).
    pub(super) fn pair(
        &self,
        a: &Structure,
        b: &Structure,
        reference: impl FnMut(usize) -> Reading,
    ) -> [(RunSummary, EnergyAccount); 2] {
        let n = a.len();
        assert!(b.len() == n, "one wheel count");
        match n {
            3 => self.pair_fixed::<3>(a, b, reference),
            4 => self.pair_fixed::<4>(a, b, reference),
            5 => self.pair_fixed::<5>(a, b, reference),
            6 => self.pair_fixed::<6>(a, b, reference),
            7 => self.pair_fixed::<7>(a, b, reference),
            8 => self.pair_fixed::<8>(a, b, reference),
            _ => {
                let rows: Vec<[F2; 3]> = lanes(a.rows(), b.rows()).collect();
                let pinv: Vec<[F2; 3]> = lanes(a.pinv(), b.pinv()).collect();
                let state = self.pair_state([a, b], rows, pinv, vec![F2::splat(0.0); n]);
                self.pair_steps(state, reference)
            }
        }
    }

    /// [`Run::pair`] with the tables in arrays of `N` wheels.
    fn pair_fixed<const N: usize>(
        &self,
        a: &Structure,
        b: &Structure,
        reference: impl FnMut(usize) -> Reading,
    ) -> [(RunSummary, EnergyAccount); 2] {
        let table = |x: &[[f64; 3]], y: &[[f64; 3]]| -> [[F2; 3]; N] {
            let v: Vec<[F2; 3]> = lanes(x, y).collect();
            v.try_into().expect("N wheels")
        };
        let rows = table(a.rows(), b.rows());
        let pinv = table(a.pinv(), b.pinv());
        let state = self.pair_state([a, b], rows, pinv, [F2::splat(0.0); N]);
        self.pair_steps(state, reference)
    }

    /// Both structures at the start of their runs under these settings.
    fn pair_state<R, C>(&self, s: [&Structure; 2], rows: R, pinv: R, command: C) -> Pair<R, C> {
        let dt = self.plan.dt;
        let lag = s.map(|st| KinematicPlant::new(st, self.start, self.payload_mass).lag(dt));
        let accounts = s.map(|st| EnergyAccount::new(st.sigma_max_sq(), st.evaluation().cond));
        let both = |f: &dyn Fn(usize) -> f64| F2([f(0), f(1)]);
        Pair {
            rows,
            pinv,
            command,
            pose: self.start.map(F2::splat),
            body: [F2::splat(0.0); 3],
            blend: both(&|l| lag[l].0),
            eta: both(&|l| lag[l].1),
            integral: [F2::splat(0.0); 3],
            count: 0,
            sum_sq: [F2::splat(0.0); 3],
            peak: [F2::splat(0.0); 3],
            initial: [F2::splat(0.0); 3],
            sigma_max_sq: both(&|l| accounts[l].sigma_max_sq),
            tolerance: both(&|l| accounts[l].tolerance),
            energy: both(&|l| accounts[l].energy),
            min_slack: both(&|l| accounts[l].min_slack),
            min_relative_slack: both(&|l| accounts[l].min_relative_slack),
            violations: [0; 2],
            max_wheel_speed: both(&|l| accounts[l].max_wheel_speed),
        }
    }

    /// Steps both lanes through the schedule, then closes them.
    #[inline(always)]
    fn pair_steps<R: AsRef<[[F2; 3]]>, C: AsRef<[F2]> + AsMut<[F2]>>(
        &self,
        mut p: Pair<R, C>,
        mut reference: impl FnMut(usize) -> Reading,
    ) -> [(RunSummary, EnergyAccount); 2] {
        let plan = self.plan;
        for k in 0..plan.steps {
            p.step(k, reference(k), plan.dt, plan.window_start, self);
        }
        let (end, _) = reference(plan.steps);
        [0, 1].map(|l| {
            let lane = |x: &[F2; 3]| x.map(|v| v.0[l]);
            let errors = ErrorStats::from_parts(
                plan.window_start,
                p.count,
                lane(&p.sum_sq),
                lane(&p.peak),
                lane(&p.initial),
            );
            let summary = RunSummary {
                steps: plan.steps,
                dt: plan.dt,
                delay_steps: plan.delay_steps,
                errors: errors.finish(pose_error(end, lane(&p.pose))),
                saturated_steps: 0,
            };
            let account = EnergyAccount {
                sigma_max_sq: p.sigma_max_sq.0[l],
                energy: p.energy.0[l],
                min_slack: p.min_slack.0[l],
                min_relative_slack: p.min_relative_slack.0[l],
                tolerance: p.tolerance.0[l],
                violations: p.violations[l],
                max_wheel_speed: p.max_wheel_speed.0[l],
                extras: None,
            };
            (summary, account)
        })
    }
}

impl<R: AsRef<[[F2; 3]]>, C: AsRef<[F2]> + AsMut<[F2]>> Pair<R, C> {
    /// Step k of `dt` (s) with the reference reading `r` at its start; the error statistics'
    /// window starts at step `window_start`.
    #[inline(always)]
    fn step(&mut self, k: usize, r: Reading, dt: f64, window_start: usize, run: &Run<'_>) {
        let (r_pose, r_velocity) = r;
        let h = F2::splat(dt);
        // The tracking error (pose_error) and its statistics (ErrorStats::add).
        let e = [
            F2::splat(r_pose[0]) - self.pose[0],
            F2::splat(r_pose[1]) - self.pose[1],
            (F2::splat(r_pose[2]) - self.pose[2]).map(wrap_angle),
        ];
        if k == 0 {
            self.initial = e.map(F2::abs);
        }
        if k >= window_start {
            self.count += 1;
            for c in 0..3 {
                self.sum_sq[c] = self.sum_sq[c] + e[c] * e[c];
                self.peak[c] = F2([0, 1].map(|l| peak_magnitude(self.peak[c].0[l], e[c].0[l])));
            }
        }
        // The controller (StructureController::command_of_error).
        let (s, c) = pair::sin_cos(self.pose[2]);
        let gains = run.gains;
        let mut w = [F2::splat(0.0); 3];
        for j in 0..3 {
            self.integral[j] = self.integral[j] + e[j] * h;
            w[j] = F2::splat(r_velocity[j])
                + F2::splat(gains.kp[j]) * e[j]
                + F2::splat(gains.ki[j]) * self.integral[j];
        }
        let v = [c * w[0] + s * w[1], -s * w[0] + c * w[1], w[2]];
        // The wheels (wheel_speeds_of), the twist they make (twist_of) and Σω² (power_of).
        let command = self.command.as_mut();
        for (o, m) in command.iter_mut().zip(self.rows.as_ref()) {
            *o = m[0] * v[0] + m[1] * v[1] + m[2] * v[2];
        }
        let mut twist = [F2::splat(0.0); 3];
        let mut power = F2::splat(-0.0);
        for (col, &om) in self.pinv.as_ref().iter().zip(command.iter()) {
            twist[0] = twist[0] + col[0] * om;
            twist[1] = twist[1] + col[1] * om;
            twist[2] = twist[2] + col[2] * om;
            power = power + om * om;
        }
        // The plant (KinematicPlant::follow, integrate_turned).
        for j in 0..3 {
            self.body[j] = self.body[j] + (self.eta * twist[j] - self.body[j]) * self.blend;
        }
        let body = self.body;
        let a = body[2] * h;
        let a2 = a * a;
        let series = (
            F2::splat(1.0) - a2 / F2::splat(6.0),
            a / F2::splat(2.0) - a * a2 / F2::splat(24.0),
        );
        // integrate_turned's series below |a| = 1e-4 (NaN takes the trigonometric form, as there).
        let size = a.abs();
        let small = F2::splat(1e-4);
        let (s_a, c_a) = if size.0.iter().all(|&x| x < 1e-4) {
            series
        } else {
            let (sa, ca) = pair::sin_cos(a);
            let trig = (sa / a, (F2::splat(1.0) - ca) / a);
            (
                size.lt_select(small, series.0, trig.0),
                size.lt_select(small, series.1, trig.1),
            )
        };
        let bx = h * (s_a * body[0] - c_a * body[1]);
        let by = h * (c_a * body[0] + s_a * body[1]);
        self.pose = [
            self.pose[0] + c * bx - s * by,
            self.pose[1] + s * bx + c * by,
            self.pose[2] + a,
        ];
        // The energy account (EnergyAccount::add).
        let bound =
            self.sigma_max_sq * (twist[0] * twist[0] + twist[1] * twist[1] + twist[2] * twist[2]);
        let slack = bound - power;
        self.min_slack = F2([0, 1].map(|l| self.min_slack.0[l].min(slack.0[l])));
        let relative = slack / bound;
        self.min_relative_slack = bound.gt_select(
            F2::splat(0.0),
            F2([0, 1].map(|l| self.min_relative_slack.0[l].min(relative.0[l]))),
            self.min_relative_slack,
        );
        for l in 0..2 {
            let tol = self.tolerance.0[l] * bound.0[l].max(f64::MIN_POSITIVE);
            if slack.0[l] < -tol {
                self.violations[l] += 1;
            }
        }
        self.energy = self.energy + power * h;
        for om in command.iter() {
            self.max_wheel_speed =
                F2([0, 1].map(|l| peak_magnitude(self.max_wheel_speed.0[l], om.0[l])));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::PiGains;
    use crate::formation::families;
    use crate::sim::engine::RunPlan;
    use crate::sim::signals::Saturation;
    use crate::trajectory::Trajectory;

    /// Debug text of `x`: f64s print the shortest text that reads back to the same bits.
    fn bits<T: std::fmt::Debug>(x: &T) -> String {
        format!("{x:?}")
    }

    #[test]
    fn each_lane_gives_its_structures_one_structure_run_bit_for_bit() {
        let formations = [
            families::grid(2, 3).unwrap(),
            families::ring(3).unwrap(),
            families::line(4).unwrap(),
            families::ring(5).unwrap(),
            families::hexdisc(1).unwrap(),
            families::ring(8).unwrap(),
            // More wheels than the loop is compiled for: its slices.
            families::grid(3, 4).unwrap(),
        ];
        let trajectories = [
            "figure8",
            "circle:radius=0.3,spin=0.05",
            "s-curve",
            "spin-translate:rate=0.1",
            "line",
        ]
        .map(|t| Trajectory::parse(t).unwrap());
        let gains = [
            PiGains::default(),
            PiGains {
                kp: [2.0, 1.5, 3.0],
                ki: [0.3, 0.2, 0.5],
            },
        ];
        let mut cases = 0;
        let mut differ = 0;
        for (i, f) in formations.iter().enumerate() {
            let pos = f.positions();
            let n = pos.len();
            let heading = |j: usize, a: f64, b: f64| a + b * j as f64 + 0.2 * i as f64;
            let ta: Vec<f64> = (0..n).map(|j| heading(j, 0.3, 1.1)).collect();
            let tb: Vec<f64> = (0..n).map(|j| heading(j, 2.0, 0.7)).collect();
            let (Ok(a), Ok(b)) = (
                Structure::new(&pos, &ta, f.wheel_radius),
                Structure::new(&pos, &tb, f.wheel_radius),
            ) else {
                continue;
            };
            for (k, tr) in trajectories.iter().enumerate() {
                let mut plan = RunPlan::new(25.0, 0.01, 0.0);
                plan.window_start = [0, 300][k % 2];
                let payload_mass = [0.0, 1.2][(i + k) % 2];
                let start = [[0.0; 3], [0.03, -0.02, 0.4]][k % 2];
                let run = Run {
                    plan: &plan,
                    start,
                    payload_mass,
                    gains: gains[(i + k) % 2],
                    saturation: Saturation::Off,
                };
                let reference = |k: usize| {
                    let s = tr.sample(k as f64 * plan.dt);
                    (s.pose, s.velocity)
                };
                let pair = run.pair(&a, &b, reference);
                let alone = [&a, &b].map(|s| run.run(&[s], reference).remove(0));
                assert_eq!(bits(&pair), bits(&alone), "{} on {k}", f.name);
                // The two lanes are different runs (different M), not one run twice.
                differ += usize::from(bits(&pair[0].1) != bits(&pair[1].1));
                cases += 1;
            }
        }
        assert!(
            cases >= 30 && differ == cases,
            "{cases} cases, {differ} with two runs"
        );
    }
}
