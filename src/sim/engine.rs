//! The fixed-step simulation engine: one loop for every run, generic over what computes the
//! command (a [`Controller`]) and what the command drives (a [`Plant`]).
//!
//! # Timing convention
//!
//! Step k covers the control period [t_k, t_k + dt) with t_k = k·dt. In step k the engine
//! 1. **measures**: samples the reference r(t_k), takes the plant's true pose p_k (its state at
//!    t_k), records the tracking error e_k = r(t_k) − p_k (heading wrapped) and hands the
//!    controller p_k plus seeded noise;
//! 2. **computes** the command u_k from that measurement and **saturates** it (the limit is part
//!    of what is sent);
//! 3. **applies** the command that leaves the delay line, u_{k−d} with d = round(delay / dt)
//!    (nothing during the first d steps: zero setpoints), held for the whole period;
//! 4. **integrates**: the plant moves from p_k to p_{k+1} under the applied command over dt (a
//!    kinematic plant exactly, a dynamic one in its own sub-steps) and reports what happened
//!    during the period in its step record;
//! 5. **records**: the observers see t_k, r(t_k), p_k, e_k, the applied command and the step
//!    record, so row k of a trace describes the period that starts at t_k.
//!
//! After the last step (k = N − 1) the final error compares p_N with r(N·dt).

use super::signals::{Applied, DelayLine, NoiseSettings, PoseNoise, Saturation};
use super::stats::{pose_error, ErrorStats, ErrorSummary};

/// Computes the command of each step from the measured pose (a feedback law plus its reference).
pub trait Controller {
    /// Number of command channels (wheels of a structure; 2 for a lone module).
    fn channels(&self) -> usize;
    /// Samples the reference at `t` (s) for this step; returns its pose (x m, y m, heading rad).
    /// Called once per step, before [`Controller::command`].
    fn reference(&mut self, t: f64) -> [f64; 3];
    /// Writes the command for the `measured` pose (m, m, rad) into `out` (one value per channel);
    /// `dt` is the control period, s.
    fn command(&mut self, measured: [f64; 3], dt: f64, out: &mut [f64]);
}

/// What a command drives: it holds the true pose and advances it one control period at a time.
pub trait Plant {
    /// What the plant reports about one control period (filled in place, so no step allocates).
    type Step;
    /// The true pose now (x m, y m, heading rad; heading not wrapped), world frame.
    fn pose(&self) -> [f64; 3];
    /// An empty step record, sized for this plant.
    fn blank_step(&self) -> Self::Step;
    /// Drives the plant for one control period of `dt` (s) with the `applied` command (one value
    /// per channel; `None` before the first command arrives: zero setpoints) and writes what
    /// happened into `out`.
    fn step(&mut self, applied: Option<&[f64]>, dt: f64, out: &mut Self::Step);
}

/// Everything the engine knows about step k, handed to the observers.
#[derive(Debug, Clone, Copy)]
pub struct StepView<'a, S> {
    /// Step index k.
    pub k: usize,
    /// Start of the step t_k = k·dt, s.
    pub t: f64,
    /// Control period, s.
    pub dt: f64,
    /// Reference pose r(t_k) (m, m, rad).
    pub reference: [f64; 3],
    /// True pose p_k at the start of the step (m, m, rad).
    pub pose: [f64; 3],
    /// Tracking error r(t_k) − p_k, heading wrapped (m, m, rad).
    pub error: [f64; 3],
    /// The command applied during the step (None before the first one arrives: zeros).
    pub applied: Option<&'a [f64]>,
    /// Whether the saturation limited the applied command.
    pub saturated: bool,
    /// The plant's record of the step.
    pub plant: &'a S,
}

impl<S> StepView<'_, S> {
    /// Channel `i` of the applied command (0 before the first command arrives).
    pub fn applied_value(&self, i: usize) -> f64 {
        self.applied.map_or(0.0, |u| u[i])
    }
}

/// Something that watches every step: energy accounts, traces.
pub trait Observer<S> {
    /// Sees step `step.k`.
    fn observe(&mut self, step: &StepView<'_, S>);
}

impl<S> Observer<S> for () {
    fn observe(&mut self, _: &StepView<'_, S>) {}
}

impl<S, A: Observer<S>, B: Observer<S>> Observer<S> for (A, B) {
    fn observe(&mut self, step: &StepView<'_, S>) {
        self.0.observe(step);
        self.1.observe(step);
    }
}

impl<S, A: Observer<S>> Observer<S> for Option<A> {
    fn observe(&mut self, step: &StepView<'_, S>) {
        if let Some(a) = self {
            a.observe(step);
        }
    }
}

/// An observer of the largest |applied command| per channel (units of the channel).
#[derive(Debug, Clone, PartialEq)]
pub struct CommandPeaks(pub Vec<f64>);

impl CommandPeaks {
    /// Zero peaks for `channels` channels.
    pub fn new(channels: usize) -> CommandPeaks {
        CommandPeaks(vec![0.0; channels])
    }
}

impl<S> Observer<S> for CommandPeaks {
    fn observe(&mut self, step: &StepView<'_, S>) {
        for (p, u) in self.0.iter_mut().zip(step.applied.unwrap_or(&[])) {
            *p = p.max(u.abs());
        }
    }
}

/// The controller-to-plant path: the command buffer, its saturation and the delay line.
#[derive(Debug, Clone)]
pub struct Actuator {
    command: Vec<f64>,
    saturation: Saturation,
    delay: DelayLine,
}

impl Actuator {
    /// A path for `channels` channels with `delay_steps` steps of delay and the given limit.
    pub fn new(channels: usize, delay_steps: usize, saturation: Saturation) -> Actuator {
        Actuator {
            command: vec![0.0; channels],
            saturation,
            delay: DelayLine::new(channels, delay_steps),
        }
    }

    /// The buffer the controller writes this step's command into.
    pub fn command_mut(&mut self) -> &mut [f64] {
        &mut self.command
    }

    /// Saturates this step's command, queues it and returns the command applied now.
    #[inline]
    pub fn release(&mut self) -> Option<Applied<'_>> {
        let saturated = self.saturation.apply(&mut self.command);
        self.delay.push(&self.command, saturated)
    }

    /// Forgets the queued commands.
    pub fn clear(&mut self) {
        self.delay.clear();
    }
}

/// The schedule of one run: step count, period, delay, noise and the statistics window.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunPlan {
    /// Control steps N.
    pub steps: usize,
    /// Control period, s.
    pub dt: f64,
    /// Command delay d, control steps.
    pub delay_steps: usize,
    /// The measurement noise.
    pub noise: NoiseSettings,
    /// First step of the error statistics' window.
    pub window_start: usize,
}

impl RunPlan {
    /// N = round(duration / dt) ≥ 1 steps of `dt` (s) with d = round(delay / dt), no noise and
    /// the statistics over the whole run (durations in s).
    pub fn new(duration: f64, dt: f64, delay: f64) -> RunPlan {
        RunPlan {
            steps: ((duration / dt).round() as usize).max(1),
            dt,
            delay_steps: (delay / dt).round() as usize,
            noise: NoiseSettings::default(),
            window_start: 0,
        }
    }
}

/// What the engine itself measured over a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSummary {
    /// Control steps N.
    pub steps: usize,
    /// Control period, s.
    pub dt: f64,
    /// Command delay d, control steps.
    pub delay_steps: usize,
    /// The tracking-error statistics.
    pub errors: ErrorSummary,
    /// Steps whose applied command had been limited by the saturation.
    pub saturated_steps: usize,
}

impl RunSummary {
    /// Simulated time N·dt, s.
    pub fn duration(&self) -> f64 {
        self.steps as f64 * self.dt
    }

    /// The delay actually used, d·dt, s.
    pub fn delay(&self) -> f64 {
        self.delay_steps as f64 * self.dt
    }

    /// Start of the statistics window, s.
    pub fn window_start_time(&self) -> f64 {
        self.errors.window_start as f64 * self.dt
    }

    /// Share of steps whose applied command was limited (0..1).
    pub fn saturated_fraction(&self) -> f64 {
        self.saturated_steps as f64 / self.steps as f64
    }
}

/// The initial pose: the reference's pose plus `offset` (m, m, rad).
pub fn offset_pose(reference: [f64; 3], offset: [f64; 3]) -> [f64; 3] {
    [
        reference[0] + offset[0],
        reference[1] + offset[1],
        reference[2] + offset[2],
    ]
}

/// Writes one CSV row of a trace (no newline): `t`, the reference, pose and error triples of the
/// step, then `rest`; numbers in shortest round-trip form.
pub(crate) fn write_csv_row<'a>(
    out: &mut String,
    t: f64,
    [reference, pose, error]: [&'a [f64; 3]; 3],
    rest: impl IntoIterator<Item = &'a f64>,
) {
    use std::fmt::Write;
    let _ = write!(out, "{t}");
    for v in reference.iter().chain(pose).chain(error).chain(rest) {
        let _ = write!(out, ",{v}");
    }
}

/// Runs `plan` (see the timing convention above): `controller` drives `plant` through
/// `saturation` and the delay line; every step goes to `observer`.
pub fn run<C, P, O>(
    plan: &RunPlan,
    controller: &mut C,
    plant: &mut P,
    saturation: Saturation,
    observer: &mut O,
) -> RunSummary
where
    C: Controller,
    P: Plant,
    O: Observer<P::Step>,
{
    let n = controller.channels();
    let dt = plan.dt;
    let mut actuator = Actuator::new(n, plan.delay_steps, saturation);
    let mut noise = PoseNoise::new(plan.noise);
    let mut errors = ErrorStats::new(plan.window_start);
    let mut record = plant.blank_step();
    let mut saturated_steps = 0usize;
    for k in 0..plan.steps {
        let t = k as f64 * dt;
        let reference = controller.reference(t);
        let pose = plant.pose();
        let error = pose_error(reference, pose);
        errors.add(k, error);
        controller.command(noise.measure(pose), dt, actuator.command_mut());
        let applied = actuator.release();
        let values = applied.map(|a| a.values);
        let saturated = applied.is_some_and(|a| a.saturated);
        plant.step(values, dt, &mut record);
        saturated_steps += usize::from(saturated);
        observer.observe(&StepView {
            k,
            t,
            dt,
            reference,
            pose,
            error,
            applied: values,
            saturated,
            plant: &record,
        });
    }
    let end = controller.reference(plan.steps as f64 * dt);
    RunSummary {
        steps: plan.steps,
        dt,
        delay_steps: plan.delay_steps,
        errors: errors.finish(pose_error(end, plant.pose())),
        saturated_steps,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 1-D integrator on x: the command is a velocity, the reference a ramp x = t.
    struct Integrator {
        x: f64,
    }

    impl Plant for Integrator {
        type Step = f64;
        fn pose(&self) -> [f64; 3] {
            [self.x, 0.0, 0.0]
        }
        fn blank_step(&self) -> f64 {
            f64::NAN
        }
        fn step(&mut self, applied: Option<&[f64]>, dt: f64, out: &mut f64) {
            let v = applied.map_or(0.0, |u| u[0]);
            self.x += v * dt;
            *out = v;
        }
    }

    /// Feed-forward 1 m/s plus a proportional term; remembers what it measured.
    struct Ramp {
        gain: f64,
        r: f64,
        measured: Vec<[f64; 3]>,
    }

    impl Controller for Ramp {
        fn channels(&self) -> usize {
            1
        }
        fn reference(&mut self, t: f64) -> [f64; 3] {
            self.r = t;
            [t, 0.0, 0.0]
        }
        fn command(&mut self, measured: [f64; 3], _dt: f64, out: &mut [f64]) {
            self.measured.push(measured);
            out[0] = 1.0 + self.gain * (self.r - measured[0]);
        }
    }

    /// What the observer saw of one step.
    #[derive(Debug, Clone, Copy)]
    struct Seen {
        k: usize,
        applied: Option<f64>,
        saturated: bool,
        plant: f64,
        error: [f64; 3],
    }

    #[derive(Default)]
    struct Log(Vec<Seen>);

    impl Observer<f64> for Log {
        fn observe(&mut self, s: &StepView<'_, f64>) {
            assert_eq!(s.t, s.k as f64 * s.dt);
            self.0.push(Seen {
                k: s.k,
                applied: s.applied.map(|u| u[0]),
                saturated: s.saturated,
                plant: *s.plant,
                error: s.error,
            });
        }
    }

    fn ramp() -> Ramp {
        Ramp {
            gain: 0.0,
            r: 0.0,
            measured: vec![],
        }
    }

    #[test]
    fn the_delay_holds_the_plant_still_then_applies_each_command_d_steps_later() {
        let plan = RunPlan::new(1.0, 0.1, 0.3);
        assert_eq!((plan.steps, plan.delay_steps), (10, 3));
        let mut log = Log::default();
        let mut c = Ramp {
            gain: 2.0,
            ..ramp()
        };
        let mut p = Integrator { x: 0.0 };
        let s = run(&plan, &mut c, &mut p, Saturation::Off, &mut log);
        for s in &log.0[..3] {
            assert!(s.applied.is_none() && s.plant == 0.0, "{s:?}");
        }
        // The command of step k, recomputed from what the controller measured, arrives at k + 3.
        for s in &log.0[3..] {
            let m = c.measured[s.k - 3];
            let sent = 1.0 + 2.0 * ((s.k - 3) as f64 * 0.1 - m[0]);
            assert_eq!(s.applied, Some(sent), "{s:?}");
            assert_eq!(s.plant, sent);
        }
        assert_eq!(s.delay(), 0.30000000000000004);
        assert_eq!(s.duration(), 1.0);
        // Held still for 0.3 s, the plant then lags the ramp; the error of step 3 is 0.3 m.
        assert!((log.0[3].error[0] - 0.3).abs() < 1e-12);
    }

    #[test]
    fn saturation_counts_the_applied_steps_and_peaks_are_per_channel() {
        let plan = RunPlan::new(1.0, 0.1, 0.1);
        let mut seen = (Log::default(), CommandPeaks::new(1));
        let s = run(
            &plan,
            &mut ramp(),
            &mut Integrator { x: 0.0 },
            Saturation::Clip(vec![0.5]),
            &mut seen,
        );
        let (log, peaks) = seen;
        // Every command (1 m/s) is clipped to 0.5; the first step applies nothing.
        assert!(!log.0[0].saturated);
        assert!(log.0[1..]
            .iter()
            .all(|r| r.saturated && r.applied == Some(0.5)));
        assert_eq!(s.saturated_steps, 9);
        assert_eq!(s.saturated_fraction(), 0.9);
        assert_eq!(peaks.0, vec![0.5]);
        // The final error is the ramp at 1 s minus 9 steps at 0.5 m/s.
        assert!((s.errors.final_error.x - (1.0 - 0.45)).abs() < 1e-12);
    }

    #[test]
    fn noise_is_seeded_and_reaches_only_the_controller() {
        let mut plan = RunPlan::new(0.5, 0.1, 0.0);
        plan.noise = NoiseSettings {
            position: 0.01,
            heading: 0.0,
            seed: 9,
        };
        let go = |plan: &RunPlan| {
            let mut c = ramp();
            let mut log = Log::default();
            run(
                plan,
                &mut c,
                &mut Integrator { x: 0.0 },
                Saturation::Off,
                &mut log,
            );
            (c.measured, log)
        };
        let (m1, log1) = go(&plan);
        let (m2, _) = go(&plan);
        assert_eq!(m1, m2);
        // The gain is 0, so the plant follows the feed-forward exactly whatever the noise: the
        // recorded errors are the true ones (0), the measurements are not.
        assert!(log1.0.iter().all(|r| r.error[0].abs() < 1e-12));
        assert!(m1
            .iter()
            .enumerate()
            .all(|(k, m)| (m[0] - k as f64 * 0.1).abs() > 1e-6 && m[2] == 0.0));
        plan.noise.seed = 10;
        assert_ne!(go(&plan).0, m1);
    }

    #[test]
    fn the_error_window_starts_where_the_plan_says() {
        let mut plan = RunPlan::new(1.0, 0.1, 0.0);
        plan.window_start = 5;
        // Starting 1 m behind with no feedback: the error is 1 m at every step.
        let s = run(
            &plan,
            &mut ramp(),
            &mut Integrator { x: -1.0 },
            Saturation::Off,
            &mut (),
        );
        assert_eq!(s.errors.window_start, 5);
        assert_eq!(s.window_start_time(), 0.5);
        assert!((s.errors.rms.x - 1.0).abs() < 1e-12 && (s.errors.initial.x - 1.0).abs() < 1e-12);
    }
}
