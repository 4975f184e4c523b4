//! One structure run: the PI structure controller drives a docked structure's wheels through the
//! engine (saturation, delay, noise) on the kinematic or the dynamic plant, with the energy account.

use super::energy::EnergyAccount;
use super::engine::{self, offset_pose, Controller, Plant, RunPlan, RunSummary};
use super::kinematic_run::{self, Reading};
use super::model::PlantModel;
use super::plant::{DynamicPlant, KinematicPlant, WheelStep};
use super::settings::{require, run_fields, BadSetting, RunFields};
use super::signals::Saturation;
use super::stats::{pose_error, DofError};
pub use super::trace::SimTrace;
use super::{SimError, Structure};
use crate::control::{PiGains, StructureController};
use crate::math;
use crate::params::{self, DEFAULT_DELAY, DEFAULT_DT, DEFAULT_DURATION};
use crate::trajectory::Trajectory;

/// Settings of one structure simulation.
#[derive(Debug, Clone)]
pub struct SimSettings {
    /// Simulated time, s (> 0).
    pub duration: f64,
    /// Control period, s (in (0, [`params::MAX_DT`]]; default [`DEFAULT_DT`] = 100 Hz).
    pub dt: f64,
    /// Command delay, s (≥ 0, rounded to whole steps; default [`DEFAULT_DELAY`], the paper's 20 ms).
    pub delay: f64,
    /// Standard deviation of the measured position noise, m (default 0).
    pub noise_position: f64,
    /// Standard deviation of the measured heading noise, rad (default 0).
    pub noise_heading: f64,
    /// Seed of the noise.
    pub seed: u64,
    /// Scale all wheel speeds together so that |ω_i| ≤ `max_wheel_speed` (default on; under the
    /// dynamic model only when [`super::DynamicModel::scale_wheels`] asks for it).
    pub saturation: bool,
    /// ω_max = v_max / R, rad/s (default 0.073 / 0.028 ≈ 2.607).
    pub max_wheel_speed: f64,
    /// Initial pose minus the reference's initial pose (m, m, rad).
    pub initial_offset: [f64; 3],
    /// Controller gains.
    pub gains: PiGains,
    /// Mass of a carried payload, kg (≥ 0; the paper uses 0.3 and 1.2); see
    /// [`super::payload_response`].
    pub payload_mass: f64,
    /// Keep the time series ([`SimTrace`]); off for energy checks that only need the [`SimReport`].
    pub record: bool,
    /// The plant model (default kinematic); see [`super::model`] for what changes under the
    /// dynamic one (saturation off by default, the payload carried rather than lagging).
    pub model: PlantModel,
}

impl Default for SimSettings {
    fn default() -> Self {
        SimSettings {
            duration: DEFAULT_DURATION,
            dt: DEFAULT_DT,
            delay: DEFAULT_DELAY,
            noise_position: 0.0,
            noise_heading: 0.0,
            seed: crate::optimize::DEFAULT_SEED,
            saturation: true,
            max_wheel_speed: params::max_wheel_speed(params::WHEEL_RADIUS),
            initial_offset: [0.0; 3],
            gains: PiGains::default(),
            payload_mass: 0.0,
            record: true,
            model: PlantModel::Kinematic,
        }
    }
}

impl SimSettings {
    /// Checks every setting; the error names it (as the CLI option) and says what is wrong.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |(field, message): BadSetting| SimError::Config { field, message };
        self.run_fields().check().map_err(bad)?;
        require("payload", self.payload_mass, false).map_err(bad)?;
        require("max-wheel-speed", self.max_wheel_speed, true).map_err(bad)?;
        self.model.validate(self.dt).map_err(SimError::Physics)?;
        self.gains.validate().map_err(|e| SimError::Config {
            field: e.setting(),
            message: e.to_string(),
        })
    }

    /// The engine's schedule: steps, delay and noise of these settings.
    pub fn plan(&self) -> RunPlan {
        self.run_fields().plan()
    }

    fn run_fields(&self) -> RunFields {
        run_fields!(self, "noise-psi")
    }

    /// The initial pose on `trajectory`: its pose at t = 0 plus `initial_offset` (m, m, rad).
    pub fn start_pose(&self, trajectory: &Trajectory) -> [f64; 3] {
        offset_pose(trajectory.sample(0.0).pose, self.initial_offset)
    }

    /// Number of control steps, round(duration / dt) (at least 1).
    pub fn steps(&self) -> usize {
        self.plan().steps
    }

    /// The delay in whole control steps, round(delay / dt).
    pub fn delay_steps(&self) -> usize {
        self.plan().delay_steps
    }
}

/// Figures of one simulation (energy check and tracking).
#[derive(Debug, Clone, PartialEq)]
pub struct SimReport {
    /// Control steps simulated.
    pub steps: usize,
    /// Control period, s.
    pub dt: f64,
    /// Simulated time, s.
    pub duration: f64,
    /// Command delay used, s (whole steps).
    pub delay: f64,
    /// The paper's indicator E = Σ_steps Σ_i ω_i² Δt, rad²/s.
    pub energy: f64,
    /// Whether Σω² ≤ σ_max²‖V‖² held at every step (to rounding: 1e-9 relative).
    pub bound_holds: bool,
    /// min over steps of σ_max²‖V‖² − Σω², rad²/s² (≥ 0 up to rounding).
    pub bound_min_slack: f64,
    /// Steps where the bound failed.
    pub bound_violations: usize,
    /// min over steps with V ≠ 0 of (σ_max²‖V‖² − Σω²)/(σ_max²‖V‖²): 0 when some step drives
    /// along the worst-case direction, 1 when no step moves (dimensionless).
    pub bound_min_relative_slack: f64,
    /// RMS tracking error over all steps (x m, y m, heading rad).
    pub rms_error: DofError,
    /// Largest |error| over all steps (x m, y m, heading rad).
    pub max_error: DofError,
    /// Error at the end of the run (x m, y m, heading rad).
    pub final_error: DofError,
    /// Largest |ω_i| reached, rad/s.
    pub max_wheel_speed: f64,
    /// Share of steps whose command was scaled down by the saturation (0..1).
    pub saturated_fraction: f64,
    /// Totals of a dynamic plant's extras (None for the kinematic plant).
    pub extras: Option<super::energy::ExtrasTotals>,
}

impl SimReport {
    fn new(run: &RunSummary, account: &EnergyAccount) -> SimReport {
        SimReport {
            steps: run.steps,
            dt: run.dt,
            duration: run.duration(),
            delay: run.delay(),
            energy: account.energy,
            bound_holds: account.violations == 0,
            bound_min_slack: account.min_slack,
            bound_violations: account.violations,
            bound_min_relative_slack: account.min_relative_slack,
            rms_error: run.errors.rms,
            max_error: run.errors.max,
            final_error: run.errors.final_error,
            max_wheel_speed: account.max_wheel_speed,
            saturated_fraction: run.saturated_fraction(),
            extras: account.extras.clone(),
        }
    }
}

/// The reference of a run sampled before it at every step's start t_k = k·dt and at its end
/// t_N = N·dt (N + 1 samples, the times the engine asks for): runs of the same settings on the
/// same trajectory (the energy check's optimum and baseline) share it instead of each sampling
/// the trajectory again; a run reads the same samples, bit for bit. It keeps what the structure
/// controller reads of a sample, the pose and the velocity.
#[derive(Debug, Clone)]
pub struct ReferenceTable {
    dt: f64,
    readings: Vec<Reading>,
}

impl ReferenceTable {
    /// The samples of `trajectory` at the step times of `settings` (its `dt` and step count).
    pub fn new(trajectory: &Trajectory, settings: &SimSettings) -> ReferenceTable {
        let plan = settings.plan();
        let readings = (0..=plan.steps)
            .map(|k| reading(trajectory, k as f64 * plan.dt))
            .collect();
        ReferenceTable {
            dt: plan.dt,
            readings,
        }
    }

    /// Number of samples (steps + 1).
    pub fn len(&self) -> usize {
        self.readings.len()
    }

    /// Always false: a table holds at least the start and the end of one step.
    pub fn is_empty(&self) -> bool {
        self.readings.is_empty()
    }

    /// Whether the table has the step times of `plan` (its period and step count).
    fn fits(&self, plan: &RunPlan) -> bool {
        self.dt == plan.dt && self.readings.len() == plan.steps + 1
    }
}

/// The pose and velocity of `trajectory` at `t` (s).
#[inline(always)]
fn reading(trajectory: &Trajectory, t: f64) -> Reading {
    let s = trajectory.sample(t);
    (s.pose, s.velocity)
}

/// Where a run's reference comes from: the trajectory, sampled as the run goes, or a table of
/// its samples at the run's step times.
#[derive(Debug, Clone, Copy)]
enum Reference<'a> {
    Live(&'a Trajectory),
    Table(&'a ReferenceTable),
}

impl Reference<'_> {
    /// The initial pose of `settings` on this reference (its pose at t = 0 plus the offset).
    fn start_pose(self, settings: &SimSettings) -> [f64; 3] {
        match self {
            Reference::Live(trajectory) => settings.start_pose(trajectory),
            Reference::Table(table) => offset_pose(table.readings[0].0, settings.initial_offset),
        }
    }

    /// The pose and velocity at the start of step `k` of `dt` (s) (k = N: at the end).
    #[inline(always)]
    fn at(self, k: usize, dt: f64) -> Reading {
        match self {
            Reference::Live(trajectory) => reading(trajectory, k as f64 * dt),
            Reference::Table(table) => table.readings[k],
        }
    }
}

/// The structure controller as the engine sees it: the PI law on the reference, its twist mapped
/// to wheel speeds Ω = M V.
struct WheelSpeedController<'a> {
    law: StructureController,
    structure: &'a Structure,
    reference: Reference<'a>,
    /// Reference samples taken so far (the index of the next one).
    sampled: usize,
    reading: Option<Reading>,
}

impl Controller for WheelSpeedController<'_> {
    fn channels(&self) -> usize {
        self.structure.len()
    }

    fn reference(&mut self, t: f64) -> [f64; 3] {
        let r = match self.reference {
            Reference::Live(trajectory) => reading(trajectory, t),
            Reference::Table(table) => table.readings[self.sampled],
        };
        self.sampled += 1;
        self.reading = Some(r);
        r.0
    }

    fn command(&mut self, measured: [f64; 3], dt: f64, out: &mut [f64]) {
        let (pose, velocity) = self
            .reading
            .expect("the engine samples the reference first");
        // StructureController::command on the sample, from its pose and velocity.
        let e = pose_error(pose, measured);
        let v = self
            .law
            .command_of_error(velocity, e, math::sin_cos(measured[2]), dt);
        self.structure.wheel_speeds(v, out);
    }
}

/// Simulates `structure` tracking `trajectory` under the PI structure controller, on the plant
/// model of `settings.model`.
///
/// Per step (see [`super::engine`] for the timing): the controller reads the (noisy) pose and
/// commands V; Ω = M V is scaled into |ω_i| ≤ ω_max when saturation is on; the command reaches the
/// wheels `delay` later (zero before); the wheels produce V = M⁺Ω; the body follows it (through
/// the payload model when loaded) and its twist is integrated exactly over the step. Under the
/// dynamic model the setpoints go to the motors' speed loops instead, the physics sub-steps
/// inside the period, the payload is carried and the scaling rule is off unless asked for. E adds
/// Σω²·dt and the bound Σω² ≤ σ_max²‖V‖² is checked on the wheel speeds and the twist they
/// produce.
pub fn simulate(
    structure: &Structure,
    trajectory: &Trajectory,
    settings: &SimSettings,
) -> Result<(SimReport, Option<SimTrace>), SimError> {
    simulate_from(structure, Reference::Live(trajectory), settings)
}

/// [`simulate`] with the reference read from `table` (made by [`ReferenceTable::new`] for these
/// settings' step times) instead of sampled: the same report and trace, bit for bit, without the
/// trajectory's sines and cosines. Errors if the table has other step times.
pub fn simulate_sampled(
    structure: &Structure,
    table: &ReferenceTable,
    settings: &SimSettings,
) -> Result<(SimReport, Option<SimTrace>), SimError> {
    if !table.fits(&settings.plan()) {
        return Err(SimError::Config {
            field: "reference",
            message: format!(
                "the reference table has {} samples {} s apart, not the {} steps of {} s + 1 of \
                 these settings",
                table.len(),
                table.dt,
                settings.steps(),
                settings.dt
            ),
        });
    }
    simulate_from(structure, Reference::Table(table), settings)
}

/// [`simulate`] on `reference`.
fn simulate_from(
    structure: &Structure,
    reference: Reference<'_>,
    settings: &SimSettings,
) -> Result<(SimReport, Option<SimTrace>), SimError> {
    settings.validate()?;
    let start = reference.start_pose(settings);
    let Some(d) = settings.model.dynamic_settings() else {
        if one_loop(settings) {
            let report = one_loop_reports(&[structure], reference, settings).remove(0);
            return Ok((report, None));
        }
        let mut plant = KinematicPlant::new(structure, start, settings.payload_mass);
        return run_on(structure, reference, settings, &mut plant);
    };
    let mut plant = DynamicPlant::new(
        structure,
        &d.physics,
        start,
        settings.payload_mass,
        d.object.clone(),
    )?;
    let result = run_on(structure, reference, settings, &mut plant)?;
    match plant.take_error() {
        Some(e) => Err(e.into()),
        None => Ok(result),
    }
}

/// [`simulate`] with any wheel plant in place of the kinematic one (e.g. a dynamic model that
/// sub-steps its motors): the same controller, saturation, delay, noise, energy account and
/// trace. The plant must start at [`SimSettings::start_pose`]; its payload model is its own.
pub fn simulate_on<P: Plant<Step = WheelStep>>(
    structure: &Structure,
    trajectory: &Trajectory,
    settings: &SimSettings,
    plant: &mut P,
) -> Result<(SimReport, Option<SimTrace>), SimError> {
    settings.validate()?;
    run_on(structure, Reference::Live(trajectory), settings, plant)
}

/// Whether `settings` is a run of [`kinematic_run`]: the kinematic plant, no measurement noise,
/// no time series.
fn one_loop(settings: &SimSettings) -> bool {
    settings.model.dynamic_settings().is_none()
        && !settings.record
        && settings.noise_position == 0.0
        && settings.noise_heading == 0.0
}

/// The reports of `settings` (validated, [`one_loop`]) for `structures` (one wheel count) on
/// `reference`, by [`kinematic_run`] in step: the reports [`run_on`] gives, bit for bit.
fn one_loop_reports(
    structures: &[&Structure],
    reference: Reference<'_>,
    settings: &SimSettings,
) -> Vec<SimReport> {
    let plan = settings.plan();
    let dt = plan.dt;
    let run = kinematic_run::Run {
        plan: &plan,
        start: reference.start_pose(settings),
        payload_mass: settings.payload_mass,
        gains: settings.gains,
        saturation: saturation(settings),
    };
    run.run(structures, |k| reference.at(k, dt))
        .iter()
        .map(|(summary, account)| SimReport::new(summary, account))
        .collect()
}

/// The reports of [`simulate`] for every one of `structures` (the same wheel count) on
/// `trajectory`, bit for bit, computed in step so that each reference sample is taken once for
/// all: for report-only runs on the kinematic plant without noise (the energy check's); `None`
/// for other settings (run [`simulate`] on each).
pub fn simulate_together(
    structures: &[&Structure],
    trajectory: &Trajectory,
    settings: &SimSettings,
) -> Result<Option<Vec<SimReport>>, SimError> {
    settings.validate()?;
    let n = structures.first().map_or(0, |s| s.len());
    if !one_loop(settings) || structures.iter().any(|s| s.len() != n) {
        return Ok(None);
    }
    Ok(Some(one_loop_reports(
        structures,
        Reference::Live(trajectory),
        settings,
    )))
}

/// The wheels' limit of `settings`: all scaled together when saturation is on and the model
/// scales wheels.
fn saturation(settings: &SimSettings) -> Saturation {
    if settings.saturation && settings.model.scales_wheels() {
        Saturation::ScaleAll(settings.max_wheel_speed)
    } else {
        Saturation::Off
    }
}

/// [`simulate_on`] on `reference` (settings already validated).
fn run_on<P: Plant<Step = WheelStep>>(
    structure: &Structure,
    reference: Reference<'_>,
    settings: &SimSettings,
    plant: &mut P,
) -> Result<(SimReport, Option<SimTrace>), SimError> {
    let plan = settings.plan();
    let mut controller = WheelSpeedController {
        law: StructureController::new(settings.gains),
        structure,
        reference,
        sampled: 0,
        reading: None,
    };
    let saturation = saturation(settings);
    let mut observer = (
        EnergyAccount::new(structure.sigma_max_sq(), structure.evaluation().cond),
        settings
            .record
            .then(|| SimTrace::with_capacity(structure.len(), plan.steps)),
    );
    let run = engine::run(&plan, &mut controller, plant, saturation, &mut observer);
    let (account, trace) = observer;
    Ok((SimReport::new(&run, &account), trace))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::structure::tests::rectangle;

    /// The rectangle on the trajectory `spec` with `cfg`: report, trace, structure and settings.
    fn recorded(spec: &str, cfg: SimSettings) -> (SimReport, SimTrace, Structure, SimSettings) {
        let s = rectangle();
        let (rep, trace) = simulate(&s, &Trajectory::parse(spec).unwrap(), &cfg).unwrap();
        (rep, trace.unwrap(), s, cfg)
    }

    fn ideal(duration: f64) -> SimSettings {
        SimSettings {
            duration,
            delay: 0.0,
            saturation: false,
            ..SimSettings::default()
        }
    }

    #[test]
    fn controller_converges_from_an_offset() {
        let s = rectangle();
        let tr = Trajectory::parse("figure8").unwrap();
        let cfg = SimSettings {
            initial_offset: [0.05, -0.04, 0.3],
            ..SimSettings::default()
        };
        let (rep, trace) = simulate(&s, &tr, &cfg).unwrap();
        let trace = trace.unwrap();
        let e0 = trace.error[0];
        assert!((e0[0] + 0.05).abs() < 1e-15 && (e0[2] + 0.3).abs() < 1e-15);
        assert!(
            rep.final_error[0] < 1e-3 && rep.final_error[1] < 1e-3 && rep.final_error[2] < 1e-3,
            "{rep:?}"
        );
        assert!(rep.bound_holds && rep.bound_violations == 0);
    }

    #[test]
    fn ideal_tracking_error_tends_to_zero() {
        // No delay, no noise, no saturation, feasible reference: the error decays with the PI
        // dynamics s² + k_p s + k_i (slowest pole ≈ 0.11 /s), then only discretisation remains.
        let s = rectangle();
        for name in ["line", "circle", "figure8", "spin-translate", "s-curve"] {
            let tr = Trajectory::parse(name).unwrap();
            let cfg = SimSettings {
                initial_offset: [0.02, 0.02, 0.1],
                ..ideal(120.0)
            };
            let (rep, _) = simulate(&s, &tr, &cfg).unwrap();
            let fe = rep.final_error;
            assert!(
                fe[0] < 1e-4 && fe[1] < 1e-4 && fe[2] < 1e-3,
                "{name}: {fe:?}"
            );
            // From zero initial error the error stays at the discretisation level.
            let (rep0, _) = simulate(&s, &tr, &ideal(60.0)).unwrap();
            let m = rep0.max_error;
            assert!(m[0] < 1e-4 && m[1] < 1e-4 && m[2] < 1e-3, "{name}: {m:?}");
        }
    }

    #[test]
    fn a_structure_that_turns_while_translating_tracks_the_path() {
        // Catches a missing world → structure rotation: with ψ turning 6 rad over the run, an
        // unrotated command would send the structure off the line.
        let s = rectangle();
        let tr = Trajectory::parse("spin-translate:rate=0.1").unwrap();
        let (rep, trace) = simulate(&s, &tr, &ideal(60.0)).unwrap();
        assert!(trace.unwrap().pose.last().unwrap()[2] > 5.9);
        // What remains is the zero-order hold: the body turns by ψ̇·dt during a step, so the
        // world velocity drifts sideways by about v·ψ̇·dt/2 = 1.5e-5 m/s until the PI catches it.
        assert!(
            rep.max_error[0] < 5e-5 && rep.max_error[1] < 5e-5,
            "{rep:?}"
        );
        assert!(rep.max_error[2] < 1e-9, "{rep:?}");
        // With the paper's 20 ms delay the lag is about speed × delay, and it is integrated away.
        let (rep, _) = simulate(&s, &tr, &SimSettings::default()).unwrap();
        assert!(
            rep.max_error[0] < 0.03 * 0.02 * 1.5 && rep.max_error[2] < 0.1 * 0.02 * 1.5,
            "{rep:?}"
        );
        assert!(
            <[f64; 3]>::from(rep.final_error).iter().all(|&e| e < 1e-4),
            "{rep:?}"
        );
    }

    #[test]
    fn energy_is_the_sum_of_squared_wheel_speeds_and_the_bound_holds() {
        let noisy = SimSettings {
            noise_position: 0.001,
            noise_heading: 0.01,
            ..SimSettings::default()
        };
        let (rep, trace, s, cfg) = recorded("figure8", noisy);
        let e: f64 = (0..trace.t.len())
            .map(|k| trace.wheels_at(k).iter().map(|w| w * w).sum::<f64>() * cfg.dt)
            .sum();
        assert!((e - rep.energy).abs() <= 1e-12 * e);
        let s2 = s.sigma_max_sq();
        for k in 0..trace.t.len() {
            let v = trace.twist[k];
            assert!(
                trace.power[k]
                    <= s2 * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) * (1.0 + 1e-12) + 1e-300
            );
        }
        assert!(rep.bound_holds && rep.bound_min_slack >= -1e-12);
    }

    /// The report of `settings` on `reference` through the generic engine ([`run_on`] with the
    /// kinematic plant), whatever the one-loop path would do.
    fn engine_report(s: &Structure, reference: Reference<'_>, settings: &SimSettings) -> SimReport {
        let start = reference.start_pose(settings);
        let mut plant = KinematicPlant::new(s, start, settings.payload_mass);
        run_on(s, reference, settings, &mut plant).unwrap().0
    }

    #[test]
    fn the_one_loop_kinematic_run_gives_the_engines_report_bit_for_bit() {
        use crate::formation::families;
        use crate::sim::energy_check::{level_settings, reference, EnergyCheckLevel};
        let formations = [
            families::grid(2, 3).unwrap(),
            families::ring(3).unwrap(),
            families::line(4).unwrap(),
            families::hexdisc(1).unwrap(),
            // More wheels than the loop is compiled for: its slices.
            families::grid(3, 4).unwrap(),
        ];
        let figure8 = reference();
        let others = [
            "circle:radius=0.3,spin=0.05",
            "s-curve",
            "spin-translate:rate=0.1",
        ];
        let mut runs = 0;
        for (i, f) in formations.iter().enumerate() {
            let pos = f.positions();
            // Headings off every symmetry, so that each formation has full rank.
            let th: Vec<f64> = (0..pos.len())
                .map(|j| 0.3 + 1.1 * j as f64 + 0.2 * i as f64)
                .collect();
            let Ok(s) = Structure::new(&pos, &th, f.wheel_radius) else {
                continue;
            };
            let lap = figure8.default_duration();
            let mut cases = vec![
                level_settings(EnergyCheckLevel::Quick, f.wheel_radius, lap),
                level_settings(EnergyCheckLevel::Full, f.wheel_radius, lap),
            ];
            // Delay, a limit low enough to scale many steps, a payload lag and an offset.
            cases.push(SimSettings {
                duration: 20.0,
                max_wheel_speed: 0.8,
                payload_mass: 1.2,
                initial_offset: [0.03, -0.02, 0.2],
                delay: 0.05,
                record: false,
                ..SimSettings::default()
            });
            for settings in &cases {
                let table = ReferenceTable::new(&figure8, settings);
                for r in [Reference::Live(&figure8), Reference::Table(&table)] {
                    let (fast, trace) = simulate_from(&s, r, settings).unwrap();
                    assert!(trace.is_none());
                    assert_eq!(
                        fast,
                        engine_report(&s, r, settings),
                        "{} {settings:?}",
                        f.name
                    );
                    runs += 1;
                }
                for spec in others {
                    let tr = Trajectory::parse(spec).unwrap();
                    let (fast, _) = simulate(&s, &tr, settings).unwrap();
                    assert_eq!(
                        fast,
                        engine_report(&s, Reference::Live(&tr), settings),
                        "{spec}"
                    );
                }
            }
            // The limited case really was limited, and delayed.
            let (limited, _) = simulate(&s, &figure8, &cases[2]).unwrap();
            assert!(
                limited.saturated_fraction > 0.1 && limited.delay > 0.0,
                "{limited:?}"
            );
        }
        assert!(runs >= 24, "{runs}");
    }

    #[test]
    fn runs_in_step_give_each_ones_report_bit_for_bit() {
        let a = rectangle();
        let b = Structure::new(a.positions(), &[2.1, 0.2, 1.0, 1.4, 3.0, 2.5], 0.028).unwrap();
        let tr = Trajectory::parse("figure8").unwrap();
        let cfg = SimSettings {
            duration: 30.0,
            max_wheel_speed: 1.0,
            record: false,
            ..SimSettings::default()
        };
        let together = simulate_together(&[&a, &b, &a], &tr, &cfg)
            .unwrap()
            .unwrap();
        let alone = |s: &Structure| simulate(s, &tr, &cfg).unwrap().0;
        assert_eq!(together, vec![alone(&a), alone(&b), alone(&a)]);
        assert_ne!(together[0], together[1]);
        // Not such a run: a time series, noise, other wheel counts; bad settings are errors.
        let recorded = SimSettings {
            record: true,
            ..cfg.clone()
        };
        assert!(simulate_together(&[&a], &tr, &recorded).unwrap().is_none());
        let noisy = SimSettings {
            noise_heading: 0.01,
            ..cfg.clone()
        };
        assert!(simulate_together(&[&a], &tr, &noisy).unwrap().is_none());
        let three = Structure::new(&a.positions()[..3], &[0.3, 1.9, 2.6], 0.028).unwrap();
        assert!(simulate_together(&[&a, &three], &tr, &cfg)
            .unwrap()
            .is_none());
        let bad = SimSettings { dt: 0.0, ..cfg };
        assert!(simulate_together(&[&a], &tr, &bad).is_err());
    }

    #[test]
    fn a_reference_table_gives_the_sampled_run_bit_for_bit() {
        let s = rectangle();
        let tr = Trajectory::parse("figure8").unwrap();
        let cfg = SimSettings {
            duration: 12.0,
            noise_position: 0.001,
            noise_heading: 0.01,
            initial_offset: [0.02, -0.01, 0.1],
            max_wheel_speed: 1.0,
            ..SimSettings::default()
        };
        let table = ReferenceTable::new(&tr, &cfg);
        assert_eq!(table.len(), cfg.steps() + 1);
        let (a, ta) = simulate(&s, &tr, &cfg).unwrap();
        let (b, tb) = simulate_sampled(&s, &table, &cfg).unwrap();
        assert!(a.saturated_fraction > 0.0, "{a:?}");
        assert_eq!(a, b);
        assert_eq!(ta.unwrap().to_csv(), tb.unwrap().to_csv());
        // A table of other step times is refused, naming the reference.
        let other = SimSettings {
            duration: 11.0,
            ..cfg.clone()
        };
        let e = simulate_sampled(&s, &table, &other).unwrap_err();
        assert!(
            matches!(
                e,
                SimError::Config {
                    field: "reference",
                    ..
                }
            ),
            "{e}"
        );
    }

    #[test]
    fn delay_holds_the_structure_still_for_the_delay() {
        let delayed = SimSettings {
            delay: 0.05,
            ..SimSettings::default()
        };
        let (rep, trace, s, cfg) = recorded("line", delayed);
        let tr = Trajectory::parse("line").unwrap();
        assert_eq!(rep.delay, 0.05);
        for k in 0..5 {
            assert!(trace.wheels_at(k).iter().all(|&w| w == 0.0));
        }
        assert!(trace.wheels_at(5).iter().any(|&w| w != 0.0));
        // The applied command at step 5 is the one computed at step 0.
        let mut c = StructureController::new(cfg.gains);
        let v0 = c.command(&tr.sample(0.0), trace.pose[0], cfg.dt);
        let mut w0 = vec![0.0; 6];
        s.wheel_speeds(v0, &mut w0);
        assert_eq!(trace.wheels_at(5), &w0[..]);
    }

    #[test]
    fn saturation_scales_all_wheels_and_keeps_the_twist_direction() {
        // 0.2 m/s is far beyond what the wheels can do.
        let fast = "line:speed=0.2,direction=0.4";
        let short = SimSettings {
            duration: 5.0,
            delay: 0.0,
            ..SimSettings::default()
        };
        let (rep, trace, _, cfg) = recorded(fast, short);
        let tr = Trajectory::parse(fast).unwrap();
        assert!(
            rep.saturated_fraction > 0.9
                && rep.max_wheel_speed <= cfg.max_wheel_speed * (1.0 + 1e-12)
        );
        // Re-run the controller on the recorded poses: the applied twist is the commanded one scaled.
        let mut c = StructureController::new(cfg.gains);
        for k in 0..trace.t.len() {
            let cmd = c.command(&tr.sample(trace.t[k]), trace.pose[k], cfg.dt);
            let v = trace.twist[k];
            let norm = |a: [f64; 3]| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
            let scale = norm(v) / norm(cmd);
            assert!(trace.saturated[k] == (scale < 1.0 - 1e-12));
            for comp in 0..3 {
                assert!((v[comp] - scale * cmd[comp]).abs() <= 1e-12 * norm(cmd));
            }
        }
    }

    #[test]
    fn payload_degrades_tracking_and_costs_energy() {
        let s = rectangle();
        let tr = Trajectory::parse("figure8").unwrap();
        let run = |m: f64| {
            simulate(
                &s,
                &tr,
                &SimSettings {
                    payload_mass: m,
                    ..SimSettings::default()
                },
            )
            .unwrap()
            .0
        };
        let (r0, r1, r2) = (run(0.0), run(0.3), run(1.2));
        let worst = |r: &SimReport| r.rms_error[0].max(r.rms_error[1]);
        assert!(
            worst(&r0) < worst(&r1) && worst(&r1) < worst(&r2),
            "{r0:?} {r1:?} {r2:?}"
        );
        assert!(r0.energy < r2.energy);
        assert!(r2.bound_holds && <[f64; 3]>::from(r2.final_error).iter().all(|&e| e < 0.01));
    }

    #[test]
    fn same_seed_same_trace_bit_for_bit() {
        let s = rectangle();
        let tr = Trajectory::parse("circle").unwrap();
        let cfg = SimSettings {
            noise_position: 0.002,
            noise_heading: 0.02,
            seed: 11,
            ..SimSettings::default()
        };
        let a = simulate(&s, &tr, &cfg).unwrap().1.unwrap();
        let b = simulate(&s, &tr, &cfg).unwrap().1.unwrap();
        assert_eq!(a.to_csv(), b.to_csv());
        let c = simulate(&s, &tr, &SimSettings { seed: 12, ..cfg })
            .unwrap()
            .1
            .unwrap();
        assert_ne!(a.to_csv(), c.to_csv());
    }

    #[test]
    fn bad_settings_name_the_option() {
        let s = rectangle();
        let tr = Trajectory::parse("line").unwrap();
        type Spoil = fn(&mut SimSettings);
        let cases: [(Spoil, &str); 6] = [
            (|c| c.duration = 0.0, "duration"),
            (|c| c.dt = -0.01, "dt"),
            (|c| c.dt = 0.2, "dt"), // coarser than every run accepts
            (|c| c.delay = f64::NAN, "delay"),
            (|c| c.noise_position = -1.0, "noise"),
            (|c| c.dt = 1e-12, "dt"),
        ];
        for (spoil, field) in cases {
            let mut cfg = SimSettings::default();
            spoil(&mut cfg);
            let e = simulate(&s, &tr, &cfg).unwrap_err();
            assert!(
                matches!(e, SimError::Config { field: f, .. } if f == field),
                "{e}"
            );
        }
    }

    /// The pre-engine reports of `omniform simulate` on the 2×3 rectangle with its optimal
    /// headings, pinned bit for bit: the shared engine must not change today's kinematic numbers.
    #[test]
    fn kinematic_runs_reproduce_the_pinned_reports() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/formations/rectangle-2x3.json");
        let f = crate::formation::Formation::from_path(std::path::Path::new(path)).unwrap();
        let headings = [
            2.094394966523844,
            5.103883764512318e-07,
            1.0471973727281787,
            1.047197729939267,
            3.141592143475961,
            2.0943952385373397,
        ];
        let s = Structure::new(&f.positions(), &headings, f.wheel_radius).unwrap();
        // Noise, offset, delay and saturation on a spinning circle.
        let circle = Trajectory::parse("circle:radius=0.3,spin=0.05").unwrap();
        let noisy = SimSettings {
            duration: circle.default_duration(),
            noise_position: 0.001,
            noise_heading: 0.01,
            seed: 5,
            initial_offset: [0.05, 0.0, 0.2],
            record: false,
            ..SimSettings::default()
        };
        let (r, _) = simulate(&s, &circle, &noisy).unwrap();
        assert_eq!((r.steps, r.bound_min_slack), (4712, 0.0));
        assert_eq!(r.energy, 286.9349222926013);
        assert_eq!(r.bound_min_relative_slack, 3.432891791503737e-05);
        assert_eq!(
            r.rms_error,
            DofError::from([
                0.005134808190305746,
                8.83755460918694e-05,
                0.020802559826147003
            ])
        );
        assert_eq!(
            r.final_error,
            DofError::from([
                0.00013589129461310783,
                3.743161499486206e-05,
                0.0010459918212899488
            ])
        );
        assert_eq!(r.max_wheel_speed, 1.793585866585952);
        // The payload lag on the figure-eight.
        let fig8 = Trajectory::parse("figure8").unwrap();
        let loaded = SimSettings {
            duration: 20.0,
            payload_mass: 1.2,
            ..SimSettings::default()
        };
        let (r, trace) = simulate(&s, &fig8, &loaded).unwrap();
        assert_eq!(r.energy, 98.45535806699135);
        assert_eq!(
            r.max_error,
            DofError::from([
                0.006478784423985284,
                0.006324089043391299,
                0.010682728541414544
            ])
        );
        assert_eq!(r.max_wheel_speed, 2.090956370125398);
        assert!(r.bound_holds && r.extras.is_none());
        // Before the first command arrives Σω² is the empty sum, −0.0, as the CSV always showed.
        let power = trace.unwrap().power;
        assert!(power[..2].iter().all(|p| *p == 0.0 && p.is_sign_negative()) && power[2] > 0.0);
    }

    /// A stand-in for a dynamic plant: the kinematic plant that also reports a constant 2 W draw.
    struct Drawing<'a>(KinematicPlant<'a>);

    impl Plant for Drawing<'_> {
        type Step = WheelStep;
        fn pose(&self) -> [f64; 3] {
            self.0.pose()
        }
        fn blank_step(&self) -> WheelStep {
            self.0.blank_step()
        }
        fn step(&mut self, applied: Option<&[f64]>, dt: f64, out: &mut WheelStep) {
            self.0.step(applied, dt, out);
            out.extras = Some(crate::sim::plant::PlantExtras {
                figures: crate::physics::PeriodFigures {
                    electrical_energy: 2.0 * dt,
                    max_current: 0.1,
                    ..Default::default()
                },
                currents: vec![0.1; 6],
                ..Default::default()
            });
        }
    }

    #[test]
    fn another_wheel_plant_plugs_in_and_its_extras_are_totalled() {
        let s = rectangle();
        let tr = Trajectory::parse("figure8").unwrap();
        let cfg = SimSettings {
            duration: 10.0,
            initial_offset: [0.01, 0.0, 0.1],
            ..SimSettings::default()
        };
        let (a, _) = simulate(&s, &tr, &cfg).unwrap();
        let mut plant = Drawing(KinematicPlant::new(&s, cfg.start_pose(&tr), 0.0));
        let (b, _) = simulate_on(&s, &tr, &cfg, &mut plant).unwrap();
        assert_eq!((a.energy, a.rms_error), (b.energy, b.rms_error));
        assert!(a.extras.is_none());
        let x = b.extras.unwrap();
        assert!((x.electrical_energy - 20.0).abs() < 1e-9, "{x:?}");
        assert_eq!((x.peak_current, x.dock_failures), (0.1, 0));
    }
}
