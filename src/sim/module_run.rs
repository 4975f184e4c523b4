//! One lone-module run: the Kanayama module controller drives a unicycle through the engine
//! (input clipping, delay, noise), and [`ModuleSim`], the same pieces stepped by a caller that
//! moves several modules at once.

use serde::Serialize;

use super::engine::{
    self, offset_pose, Actuator, CommandPeaks, Controller, Observer, RunPlan, StepView,
};
use super::plant::UnicyclePlant;
use super::settings::{run_fields, BadSetting};
use super::signals::Saturation;
use super::stats::DofError;
use crate::control::UnicycleReference;
use crate::control::{ControlError, ModuleCommand, ModuleController, ModuleReference};
use crate::params::{DEFAULT_DELAY, DEFAULT_DT, DEFAULT_DURATION, SETTLING_FRACTION};

/// Why a module simulation cannot run.
#[derive(Debug, thiserror::Error)]
pub enum ModuleError {
    /// A setting is out of range.
    #[error("{field}: {message}")]
    Config {
        /// The setting (CLI option name without dashes).
        field: &'static str,
        /// What is wrong.
        message: String,
    },
}

impl From<ControlError> for ModuleError {
    fn from(e: ControlError) -> ModuleError {
        ModuleError::Config {
            field: e.setting(),
            message: e.to_string(),
        }
    }
}

/// Settings of one lone-module simulation.
#[derive(Debug, Clone)]
pub struct ModuleSettings {
    /// Simulated time, s (> 0).
    pub duration: f64,
    /// Control period, s (in (0, [`crate::params::MAX_DT`]]; default [`DEFAULT_DT`]).
    pub dt: f64,
    /// Command delay, s (≥ 0, rounded to whole steps; default [`DEFAULT_DELAY`], the paper's 20 ms).
    pub delay: f64,
    /// Initial pose minus the reference's initial pose (x m, y m, θ rad).
    pub initial_offset: [f64; 3],
    /// Standard deviation of the measured position noise, m (default 0).
    pub noise_position: f64,
    /// Standard deviation of the measured heading noise, rad (default 0).
    pub noise_heading: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// Controller gains and limits.
    pub controller: ModuleController,
    /// Keep the time series ([`ModuleTrace`]).
    pub record: bool,
}

impl Default for ModuleSettings {
    fn default() -> Self {
        ModuleSettings {
            duration: DEFAULT_DURATION,
            dt: DEFAULT_DT,
            delay: DEFAULT_DELAY,
            initial_offset: [0.0; 3],
            noise_position: 0.0,
            noise_heading: 0.0,
            seed: crate::optimize::DEFAULT_SEED,
            controller: ModuleController::default(),
            record: true,
        }
    }
}

impl ModuleSettings {
    /// Checks every setting; the error names it (as the CLI option) and says what is wrong.
    pub fn validate(&self) -> Result<(), ModuleError> {
        let bad = |(field, message): BadSetting| ModuleError::Config { field, message };
        run_fields!(self, "noise-theta").check().map_err(bad)?;
        self.controller.limits.validate()?;
        Ok(self.controller.gains.validate()?)
    }

    /// The engine's schedule: steps, delay, noise and the window after [`SETTLING_FRACTION`].
    pub fn plan(&self) -> RunPlan {
        let plan = run_fields!(self, "noise-theta").plan();
        RunPlan {
            window_start: ((plan.steps as f64) * SETTLING_FRACTION).floor() as usize,
            ..plan
        }
    }
}

/// Summary of a lone-module run; error statistics over t ≥ `settle_time`.
#[derive(Debug, Clone, Serialize)]
pub struct ModuleReport {
    /// Control steps.
    pub steps: usize,
    /// Control period, s.
    pub dt: f64,
    /// Simulated time, s.
    pub duration: f64,
    /// Applied command delay, s (whole steps).
    pub delay: f64,
    /// Start of the statistics window ([`SETTLING_FRACTION`] of the run), s.
    pub settle_time: f64,
    /// RMS of reference − pose over the window (world frame; heading wrapped).
    pub rms_error: DofError,
    /// Largest |reference − pose| over the window.
    pub max_error: DofError,
    /// |reference − pose| at the end.
    pub final_error: DofError,
    /// Initial |reference − pose|.
    pub initial_error: DofError,
    /// Largest applied |v|, m/s.
    pub max_speed: f64,
    /// Largest applied |θ̇|, rad/s.
    pub max_steering_rate: f64,
    /// Fraction of steps whose command was clipped by a limit.
    pub saturated_fraction: f64,
}

/// The time series of a lone-module run, one entry per step (at the step's start).
#[derive(Debug, Clone, Default)]
pub struct ModuleTrace {
    /// Times, s.
    pub t: Vec<f64>,
    /// Reference pose (x, y, θ_r).
    pub reference: Vec<[f64; 3]>,
    /// Actual pose (θ continuous).
    pub pose: Vec<[f64; 3]>,
    /// reference − pose, world frame, θ wrapped.
    pub error: Vec<[f64; 3]>,
    /// Applied command (v m/s, θ̇ rad/s).
    pub command: Vec<[f64; 2]>,
}

impl ModuleTrace {
    /// CSV with header `t,x_ref,y_ref,theta_ref,x,y,theta,e_x,e_y,e_theta,v,steer`.
    pub fn to_csv(&self) -> String {
        let mut s = String::from("t,x_ref,y_ref,theta_ref,x,y,theta,e_x,e_y,e_theta,v,steer\n");
        for k in 0..self.t.len() {
            let row = [&self.reference[k], &self.pose[k], &self.error[k]];
            engine::write_csv_row(&mut s, self.t[k], row, &self.command[k]);
            s.push('\n');
        }
        s
    }
}

impl<S> Observer<S> for ModuleTrace {
    fn observe(&mut self, s: &StepView<'_, S>) {
        self.t.push(s.t);
        self.reference.push(s.reference);
        self.pose.push(s.pose);
        self.error.push(s.error);
        self.command.push([s.applied_value(0), s.applied_value(1)]);
    }
}

/// The limits of `controller` as the actuator's per-input clipping.
fn clipping(controller: &ModuleController) -> Saturation {
    Saturation::Clip(controller.limits.bounds().to_vec())
}

/// One lone module under the controller, stepped by the caller (used for several modules at once).
///
/// Each step measures the pose (plus noise, if the caller adds it), computes the law's command,
/// clips it and queues it; the command applied during the step is the one computed `delay_steps`
/// steps earlier (nothing before that) — the engine's actuator and unicycle plant.
#[derive(Debug, Clone)]
pub struct ModuleSim {
    controller: ModuleController,
    plant: UnicyclePlant,
    actuator: Actuator,
}

impl ModuleSim {
    /// A module at `pose` (m, m, rad) with `delay_steps` steps of command delay.
    pub fn new(pose: [f64; 3], controller: ModuleController, delay_steps: usize) -> ModuleSim {
        ModuleSim {
            controller,
            plant: UnicyclePlant { pose },
            actuator: Actuator::new(2, delay_steps, clipping(&controller)),
        }
    }

    /// Current pose (x m, y m, θ rad; θ not wrapped, so it is continuous).
    pub fn pose(&self) -> [f64; 3] {
        self.plant.pose
    }

    /// The controller (gains and limits).
    pub fn controller(&self) -> &ModuleController {
        &self.controller
    }

    /// One control step of `dt` (s) towards `r`, measuring `measured` (the pose plus noise);
    /// returns the command applied during the step.
    pub fn step_measured(
        &mut self,
        r: &UnicycleReference,
        measured: [f64; 3],
        dt: f64,
    ) -> ModuleCommand {
        let u = self.controller.desired(r, measured);
        self.actuator.command_mut().copy_from_slice(&u);
        let applied = self.actuator.release();
        let cmd = applied.map_or(
            ModuleCommand {
                v: 0.0,
                steer: 0.0,
                saturated: false,
            },
            |a| ModuleCommand {
                v: a.values[0],
                steer: a.values[1],
                saturated: a.saturated,
            },
        );
        engine::Plant::step(&mut self.plant, applied.map(|a| a.values), dt, &mut ());
        cmd
    }

    /// One noise-free control step of `dt` (s) towards `r`; returns the applied command.
    pub fn step(&mut self, r: &UnicycleReference, dt: f64) -> ModuleCommand {
        let measured = self.plant.pose;
        self.step_measured(r, measured, dt)
    }

    /// Forgets queued commands (a docked module hands over to the structure controller).
    pub fn clear_queue(&mut self) {
        self.actuator.clear();
    }
}

/// The module controller as the engine sees it: Kanayama's law on a unicycle reference.
struct Tracker<'a> {
    law: ModuleController,
    reference: &'a dyn ModuleReference,
    current: Option<UnicycleReference>,
}

impl Controller for Tracker<'_> {
    fn channels(&self) -> usize {
        2
    }

    fn reference(&mut self, t: f64) -> [f64; 3] {
        let r = self.reference.at(t);
        self.current = Some(r);
        r.pose()
    }

    fn command(&mut self, measured: [f64; 3], _dt: f64, out: &mut [f64]) {
        let r = self
            .current
            .expect("the engine samples the reference first");
        out.copy_from_slice(&self.law.desired(&r, measured));
    }
}

/// Simulates one module tracking `reference` from its initial pose plus `settings.initial_offset`.
pub fn simulate_module(
    reference: &dyn ModuleReference,
    settings: &ModuleSettings,
) -> Result<(ModuleReport, Option<ModuleTrace>), ModuleError> {
    settings.validate()?;
    let plan = settings.plan();
    let law = settings.controller;
    let mut plant = UnicyclePlant {
        pose: offset_pose(reference.at(0.0).pose(), settings.initial_offset),
    };
    let mut tracker = Tracker {
        law,
        reference,
        current: None,
    };
    let trace = settings.record.then(|| ModuleTrace {
        t: Vec::with_capacity(plan.steps),
        reference: Vec::with_capacity(plan.steps),
        pose: Vec::with_capacity(plan.steps),
        error: Vec::with_capacity(plan.steps),
        command: Vec::with_capacity(plan.steps),
    });
    let mut observer = (CommandPeaks::new(2), trace);
    let run = engine::run(
        &plan,
        &mut tracker,
        &mut plant,
        clipping(&law),
        &mut observer,
    );
    let (CommandPeaks(peak), trace) = observer;
    let report = ModuleReport {
        steps: run.steps,
        dt: run.dt,
        duration: run.duration(),
        delay: run.delay(),
        settle_time: run.window_start_time(),
        rms_error: run.errors.rms,
        max_error: run.errors.max,
        final_error: run.errors.final_error,
        initial_error: run.errors.initial,
        max_speed: peak[0],
        max_steering_rate: peak[1],
        saturated_fraction: run.saturated_fraction(),
    };
    Ok((report, trace))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::MAX_STEERING_RATE;
    use crate::params::MAX_LINEAR_SPEED;
    use crate::trajectory::Trajectory;

    fn circle() -> Trajectory {
        Trajectory::parse("circle:radius=0.25").unwrap()
    }

    /// Case 1 of the paper: a lone module on a circle of radius 0.25 m from an initial offset.
    ///
    /// The bound: on a circle the reference speed and turn rate are constant, so a delayed command
    /// equals the current one and the steady state is exact (the final error must vanish, delay or
    /// not). What the window after the first 20 % (7.85 s) sees is the tail of the transient: the
    /// slowest linearized pole of the default gains is ≈ 0.64 /s, so from an offset of |e_0| ≈ 71 mm
    /// the error there is about |e_0|·e^(−0.64·7.85) ≈ 0.5 mm. Bound the largest position error in
    /// the window by 1 mm (2×) and its RMS by 0.5 mm, the heading RMS by 0.01 rad.
    #[test]
    fn case_1_circle_converges_from_an_offset() {
        let tr = circle();
        let cfg = ModuleSettings {
            duration: tr.default_duration(),
            initial_offset: [0.05, -0.05, 0.4],
            ..ModuleSettings::default()
        };
        let (rep, trace) = simulate_module(&tr, &cfg).unwrap();
        let trace = trace.unwrap();
        assert!((trace.error[0][0] + 0.05).abs() < 1e-15);
        assert!(rep.max_error.x.hypot(rep.max_error.y) < 1e-3, "{rep:?}");
        assert!(
            rep.rms_error.x < 5e-4 && rep.rms_error.y < 5e-4 && rep.rms_error.heading < 0.01,
            "{rep:?}"
        );
        assert!(rep.final_error.x.hypot(rep.final_error.y) < 1e-9, "{rep:?}");
        assert!(rep.max_speed <= MAX_LINEAR_SPEED && rep.max_steering_rate <= MAX_STEERING_RATE);
        // The window really starts after the transient: the first steps err by centimetres.
        assert!(trace.error[10][0].hypot(trace.error[10][1]) > 0.03);
        // A larger delay (100 ms) still converges: the loop's bandwidth (≈ 1.2 rad/s) is far
        // below 1/delay.
        let (slow, _) = simulate_module(
            &tr,
            &ModuleSettings {
                delay: 0.1,
                record: false,
                ..cfg.clone()
            },
        )
        .unwrap();
        assert!(
            slow.final_error.x.hypot(slow.final_error.y) < 1e-6,
            "{slow:?}"
        );
    }

    #[test]
    fn other_followable_trajectories_converge() {
        for name in ["line", "figure8", "s-curve"] {
            let tr = Trajectory::parse(name).unwrap();
            let cfg = ModuleSettings {
                duration: tr.default_duration().min(60.0),
                initial_offset: [0.02, 0.03, -0.2],
                record: false,
                ..ModuleSettings::default()
            };
            let (rep, _) = simulate_module(&tr, &cfg).unwrap();
            assert!(
                rep.final_error.x.hypot(rep.final_error.y) < 3e-3,
                "{name}: {rep:?}"
            );
        }
    }

    #[test]
    fn turning_on_the_spot_converges_with_k4_only() {
        // A standing reference facing π/2 from a module facing 0: only k_4 turns it.
        let r = |_t: f64| UnicycleReference {
            x: 0.0,
            y: 0.0,
            theta: 1.5,
            v: 0.0,
            omega: 0.0,
        };
        let cfg = ModuleSettings {
            duration: 20.0,
            initial_offset: [0.0, 0.0, -1.5],
            ..ModuleSettings::default()
        };
        let (rep, _) = simulate_module(&r, &cfg).unwrap();
        assert!(rep.final_error.heading < 1e-3, "{rep:?}");
        assert!(rep.final_error.x.hypot(rep.final_error.y) < 1e-12);
    }

    #[test]
    fn same_seed_same_run_and_bad_settings_name_the_option() {
        let tr = circle();
        let cfg = ModuleSettings {
            duration: 10.0,
            noise_position: 0.001,
            noise_heading: 0.01,
            seed: 5,
            ..ModuleSettings::default()
        };
        let a = simulate_module(&tr, &cfg).unwrap().1.unwrap();
        let b = simulate_module(&tr, &cfg).unwrap().1.unwrap();
        assert_eq!(a.pose, b.pose);
        let c = simulate_module(
            &tr,
            &ModuleSettings {
                seed: 6,
                ..cfg.clone()
            },
        )
        .unwrap()
        .1
        .unwrap();
        assert_ne!(a.pose, c.pose);
        for (bad, field) in [
            (
                ModuleSettings {
                    dt: 0.0,
                    ..cfg.clone()
                },
                "dt",
            ),
            (
                ModuleSettings {
                    delay: -1.0,
                    ..cfg.clone()
                },
                "delay",
            ),
            (
                ModuleSettings {
                    duration: f64::NAN,
                    ..cfg.clone()
                },
                "duration",
            ),
            (
                ModuleSettings {
                    initial_offset: [f64::INFINITY, 0.0, 0.0],
                    ..cfg.clone()
                },
                "offset",
            ),
        ] {
            let e = simulate_module(&tr, &bad).unwrap_err();
            assert!(
                matches!(e, ModuleError::Config { field: f, .. } if f == field),
                "{e}"
            );
        }
    }

    /// The pre-engine reports of `omniform track-module` (Case 1 and a noisy figure-eight),
    /// pinned bit for bit: the shared engine must not change today's numbers.
    #[test]
    fn module_runs_reproduce_the_pinned_reports() {
        let offset = [0.05, -0.05, 0.4];
        let tr = circle();
        let case1 = ModuleSettings {
            duration: tr.default_duration(),
            initial_offset: offset,
            ..ModuleSettings::default()
        };
        let (r, _) = simulate_module(&tr, &case1).unwrap();
        assert_eq!((r.steps, r.settle_time), (3927, 7.8500000000000005));
        assert_eq!(
            r.rms_error,
            DofError::from([
                7.035701922562339e-05,
                4.155698439372511e-05,
                0.001255915400674753
            ])
        );
        assert_eq!(
            r.max_error,
            DofError::from([
                0.0004399813950271281,
                0.0003064670837285288,
                0.008295832567789319
            ])
        );
        assert_eq!(
            r.initial_error,
            DofError::from([0.05, 0.05, 0.40000000000000036])
        );
        assert_eq!(
            (r.max_speed, r.max_steering_rate),
            (0.040344027219723376, 1.3895496126656774)
        );
        let fig8 = Trajectory::parse("figure8").unwrap();
        let noisy = ModuleSettings {
            duration: fig8.default_duration(),
            initial_offset: offset,
            noise_position: 0.001,
            seed: 3,
            ..ModuleSettings::default()
        };
        let (r, _) = simulate_module(&fig8, &noisy).unwrap();
        assert_eq!(
            r.rms_error,
            DofError::from([
                9.804946493786499e-05,
                7.372048242980659e-05,
                0.0014415017854141124
            ])
        );
        assert_eq!(
            r.final_error,
            DofError::from([
                6.429378898312721e-06,
                7.86780520768679e-06,
                0.0017451896457696403
            ])
        );
        assert_eq!(
            (r.max_speed, r.max_steering_rate),
            (0.07293436001505307, 1.3840807782164346)
        );
    }

    /// [`ModuleSim`] is the engine's actuator and plant stepped by hand: it retraces the run.
    #[test]
    fn module_sim_steps_exactly_like_the_engine_run() {
        let tr = circle();
        let cfg = ModuleSettings {
            duration: 5.0,
            initial_offset: [0.02, -0.01, 2.5],
            ..ModuleSettings::default()
        };
        let (rep, trace) = simulate_module(&tr, &cfg).unwrap();
        let trace = trace.unwrap();
        assert!(rep.saturated_fraction > 0.0, "{rep:?}");
        let mut m = ModuleSim::new(trace.pose[0], cfg.controller, cfg.plan().delay_steps);
        for k in 0..trace.t.len() {
            assert_eq!(m.pose(), trace.pose[k], "step {k}");
            let cmd = m.step(&tr.at(trace.t[k]), cfg.dt);
            assert_eq!([cmd.v, cmd.steer], trace.command[k], "step {k}");
        }
        // After clearing the queue nothing is applied for the delay's two steps.
        m.clear_queue();
        for _ in 0..2 {
            let c = m.step(&tr.at(5.0), cfg.dt);
            assert_eq!((c.v, c.steer, c.saturated), (0.0, 0.0, false));
        }
        assert_ne!(m.step(&tr.at(5.0), cfg.dt).v, 0.0);
    }
}
