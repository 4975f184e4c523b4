//! The energy check that `optimize` records beside θ: the structure controller with the optimal
//! headings on a figure-eight with heading changes, against a simple baseline, on the kinematic
//! plant (quick, full) or the dynamic one (electrical energy, copper loss, slip, docks).

use super::compare::{alternatives, tangential, Configuration, ConfigurationRow};
use super::{
    simulate_sampled, simulate_together, PlantModel, ReferenceTable, SimError, SimSettings,
    Structure, StructureBody,
};
use crate::params::{max_wheel_speed, MAX_LINEAR_SPEED};
use crate::trajectory::Trajectory;

/// How much simulation the energy check runs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EnergyCheckLevel {
    /// One 60 s figure-eight lap at 100 Hz, no delay, no saturation (both runs ≈ 8 M instructions,
    /// under 1 ms, for six modules).
    Quick,
    /// Two laps with the paper's 20 ms command delay and wheel-speed saturation.
    Full,
    /// One lap with the 20 ms delay on the dynamic model (default physics; the motors'
    /// voltage limit is the saturation).
    Dynamic,
}

impl EnergyCheckLevel {
    /// "quick", "full" or "dynamic".
    pub fn name(self) -> &'static str {
        match self {
            EnergyCheckLevel::Quick => "quick",
            EnergyCheckLevel::Full => "full",
            EnergyCheckLevel::Dynamic => "dynamic",
        }
    }
}

/// The check: reference, settings, the optimal headings' figures and the baseline's.
#[derive(Debug, Clone)]
pub struct EnergyCheck {
    /// Quick or full.
    pub level: EnergyCheckLevel,
    /// The reference trajectory.
    pub trajectory: Trajectory,
    /// The simulation settings.
    pub settings: SimSettings,
    /// The given (optimal) headings' run and direction sweep.
    pub optimal: ConfigurationRow,
    /// The baseline's: all wheels tangential, or the first full-rank alternative.
    pub baseline: Option<ConfigurationRow>,
}

/// The reference: a figure-eight whose peak speed is 60 % of v_max and whose heading swings ±0.5 rad.
pub fn reference() -> Trajectory {
    // Peak speed of x = a sin ωt, y = (a/2) sin 2ωt is √2·a·ω, at t = 0.
    let size = 0.3;
    let peak = 0.6 * MAX_LINEAR_SPEED;
    let period = std::f64::consts::TAU * std::f64::consts::SQRT_2 * size / peak;
    Trajectory::Figure8 {
        size,
        period,
        heading_amplitude: 0.5,
    }
}

/// Settings for `level` for a structure with wheel radius `wheel_radius` (m), one lap of
/// `duration` (s).
pub fn level_settings(level: EnergyCheckLevel, wheel_radius: f64, duration: f64) -> SimSettings {
    let base = SimSettings {
        max_wheel_speed: max_wheel_speed(wheel_radius),
        record: false,
        ..SimSettings::default()
    };
    match level {
        EnergyCheckLevel::Quick => SimSettings {
            duration,
            delay: 0.0,
            saturation: false,
            ..base
        },
        EnergyCheckLevel::Full => SimSettings {
            duration: 2.0 * duration,
            ..base
        },
        EnergyCheckLevel::Dynamic => SimSettings {
            duration,
            model: PlantModel::dynamic(),
            ..base
        },
    }
}

/// What an energy check runs, before any headings are known: the reference, the settings and
/// the structure's geometry. Its two runs read one [`CheckPlan::table`] and are independent:
/// [`CheckPlan::baseline_run`] needs no headings (so `optimize` runs it during the search),
/// [`CheckPlan::optimal_run`] is the given headings'; [`CheckPlan::assemble`] joins them.
#[derive(Debug, Clone)]
pub struct CheckPlan<'a> {
    /// Quick, full or dynamic.
    pub level: EnergyCheckLevel,
    /// The reference trajectory ([`reference`]).
    pub trajectory: Trajectory,
    /// The simulation settings of `level` ([`level_settings`], sized by the body).
    pub settings: SimSettings,
    positions: &'a [[f64; 2]],
    wheel_radius: f64,
    body: &'a StructureBody,
}

impl<'a> CheckPlan<'a> {
    /// The check of modules at `positions` (m) with wheel radius `wheel_radius` (m) and the
    /// modules' `body` (diameter in m and docks: the dynamic level's bodies), keeping the time
    /// series when `record`.
    pub fn new(
        positions: &'a [[f64; 2]],
        wheel_radius: f64,
        body: &'a StructureBody,
        level: EnergyCheckLevel,
        record: bool,
    ) -> CheckPlan<'a> {
        let trajectory = reference();
        let base = level_settings(level, wheel_radius, trajectory.default_duration());
        let settings = SimSettings {
            record,
            model: base.model.with_module_diameter(body.module_diameter),
            ..base
        };
        CheckPlan {
            level,
            trajectory,
            settings,
            positions,
            wheel_radius,
            body,
        }
    }

    /// The run of `configuration` on its `structure` under the plan, its reference read from
    /// `table`.
    fn row(
        &self,
        configuration: Configuration,
        structure: Structure,
        table: &ReferenceTable,
    ) -> Result<ConfigurationRow, SimError> {
        self.run_row(configuration, self.with_body(structure), table)
    }

    /// The run of `configuration` on its `structure`, which has the plan's bodies already.
    fn run_row(
        &self,
        configuration: Configuration,
        structure: Structure,
        table: &ReferenceTable,
    ) -> Result<ConfigurationRow, SimError> {
        let run = simulate_sampled(&structure, table, &self.settings)?;
        Ok(ConfigurationRow::of_run(configuration, structure, run))
    }

    /// The reference sampled at the plan's step times (both runs read it).
    pub fn table(&self) -> ReferenceTable {
        ReferenceTable::new(&self.trajectory, &self.settings)
    }

    /// The baseline's run on `table` ([`CheckPlan::table`]): all wheels tangential or the first
    /// full-rank of two hand-designed alternatives (None when none has full rank).
    pub fn baseline_run(
        &self,
        table: &ReferenceTable,
    ) -> Result<Option<ConfigurationRow>, SimError> {
        self.baseline()
            .map(|(c, s)| self.row(c, s, table))
            .transpose()
    }

    /// The baseline configuration and its structure: all wheels tangential or the first
    /// full-rank of two hand-designed alternatives (None when none has full rank).
    fn baseline(&self) -> Option<(Configuration, Structure)> {
        let mut candidates = vec![Configuration {
            name: "tangential".into(),
            headings: tangential(self.positions),
        }];
        candidates.extend(alternatives(self.positions, 0).into_iter().skip(1).take(2));
        candidates.into_iter().find_map(|c| {
            Structure::new(self.positions, &c.headings, self.wheel_radius)
                .ok()
                .map(|s| (c, s))
        })
    }

    /// The run of `headings` (rad) on `table` ([`CheckPlan::table`]); errors if M is
    /// rank-deficient with them.
    pub fn optimal_run(
        &self,
        headings: &[f64],
        table: &ReferenceTable,
    ) -> Result<ConfigurationRow, SimError> {
        let (configuration, structure) = self.optimal(headings)?;
        self.row(configuration, structure, table)
    }

    /// The configuration of `headings` (rad) and its structure; errors if M is rank-deficient.
    fn optimal(&self, headings: &[f64]) -> Result<(Configuration, Structure), SimError> {
        let structure = Structure::new(self.positions, headings, self.wheel_radius)?;
        let configuration = Configuration {
            name: "optimized".into(),
            headings: headings.to_vec(),
        };
        Ok((configuration, structure))
    }

    /// Both runs ([`CheckPlan::optimal_run`] of `headings`, [`CheckPlan::baseline_run`]), the
    /// same rows bit for bit: in step, each reference sample taken once for both and no table
    /// kept, when the level allows it (the kinematic plant, no time series); else on one table.
    pub fn both_runs(
        &self,
        headings: &[f64],
    ) -> (
        Result<ConfigurationRow, SimError>,
        Result<Option<ConfigurationRow>, SimError>,
    ) {
        // Each configuration's structure is built once (with the plan's bodies), for either path.
        let optimal = self.optimal(headings).map(|(c, s)| (c, self.with_body(s)));
        let baseline = self.baseline().map(|(c, s)| (c, self.with_body(s)));
        if let (Ok((_, os)), Some((_, bs))) = (&optimal, &baseline) {
            match simulate_together(&[os, bs], &self.trajectory, &self.settings) {
                Ok(Some(mut reports)) => {
                    let (b, o) = (reports.pop(), reports.pop());
                    let ((oc, os), (bc, bs)) = (optimal.expect("Ok"), baseline.expect("Some"));
                    return (
                        Ok(ConfigurationRow::of_run(
                            oc,
                            os,
                            (o.expect("two reports"), None),
                        )),
                        Ok(Some(ConfigurationRow::of_run(
                            bc,
                            bs,
                            (b.expect("two reports"), None),
                        ))),
                    );
                }
                Err(e) => return (Err(e), Ok(None)),
                Ok(None) => {}
            }
        }
        let table = self.table();
        (
            optimal.and_then(|(c, s)| self.run_row(c, s, &table)),
            baseline
                .map(|(c, s)| self.run_row(c, s, &table))
                .transpose(),
        )
    }

    /// `structure` with the plan's bodies (the dynamic level's module diameter and docks).
    fn with_body(&self, structure: Structure) -> Structure {
        structure.with_body(Some(self.body.clone()))
    }

    /// The check of the two runs ([`CheckPlan::optimal_run`], [`CheckPlan::baseline_run`]):
    /// the optimum's error first, then the baseline's.
    pub fn assemble(
        self,
        optimal: Result<ConfigurationRow, SimError>,
        baseline: Result<Option<ConfigurationRow>, SimError>,
    ) -> Result<EnergyCheck, SimError> {
        let optimal = optimal?;
        let baseline = baseline?;
        Ok(EnergyCheck {
            level: self.level,
            trajectory: self.trajectory,
            settings: self.settings,
            optimal,
            baseline,
        })
    }
}

/// Runs the check for `headings` (rad) at `positions` (m) with wheel radius `wheel_radius` (m)
/// and the modules' `body` (diameter in m and docks: the dynamic level's bodies), keeping the
/// time series when `record`; errors if M is rank-deficient. The plan's two runs together
/// ([`CheckPlan::both_runs`]; `optimize` runs the baseline's beside the search of a large formation).
pub fn run(
    positions: &[[f64; 2]],
    headings: &[f64],
    wheel_radius: f64,
    body: &StructureBody,
    level: EnergyCheckLevel,
    record: bool,
) -> Result<EnergyCheck, SimError> {
    let plan = CheckPlan::new(positions, wheel_radius, body, level, record);
    let (optimal, baseline) = plan.both_runs(headings);
    plan.assemble(optimal, baseline)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The check of modules of diameter `d` (m) at `pos`, docked where they touch, R = 0.028 m.
    fn check(
        pos: &[[f64; 2]],
        th: &[f64],
        d: f64,
        level: EnergyCheckLevel,
        record: bool,
    ) -> EnergyCheck {
        let body = StructureBody {
            module_diameter: d,
            docks: crate::physics::docks::infer_docks(pos, d, crate::formation::DOCK_TOLERANCE),
        };
        run(pos, th, 0.028, &body, level, record).unwrap()
    }

    #[test]
    fn the_plans_two_halves_make_the_whole_check() {
        let pos = [[-0.1, 0.0], [0.1, 0.0], [0.0, 0.1], [0.0, -0.1]];
        let th = [0.3, 1.9, 3.4, 0.8];
        let whole = check(&pos, &th, 0.1, EnergyCheckLevel::Quick, false);
        let body = StructureBody {
            module_diameter: 0.1,
            docks: vec![],
        };
        let plan = CheckPlan::new(&pos, 0.028, &body, EnergyCheckLevel::Quick, false);
        let table = plan.table();
        let baseline = plan.baseline_run(&table);
        assert_eq!(
            baseline
                .as_ref()
                .unwrap()
                .as_ref()
                .unwrap()
                .configuration
                .name,
            "tangential"
        );
        let optimal = plan.optimal_run(&th, &table);
        let halves = plan.assemble(optimal, baseline).unwrap();
        // The whole check ran both in step without a table; the halves read one.
        assert_eq!(halves.optimal.report, whole.optimal.report);
        assert_eq!(halves.optimal.sweep, whole.optimal.sweep);
        let (hb, wb) = (halves.baseline.unwrap(), whole.baseline.unwrap());
        assert_eq!((hb.report, hb.sweep), (wb.report, wb.sweep));
        // Recording the time series takes the table path (the structures built once there too).
        for (level, record) in [
            (EnergyCheckLevel::Full, false),
            (EnergyCheckLevel::Quick, false),
            (EnergyCheckLevel::Quick, true),
        ] {
            let plan = CheckPlan::new(&pos, 0.028, &body, level, record);
            let (o, b) = plan.both_runs(&th);
            let table = plan.table();
            assert_eq!(
                o.unwrap().report,
                plan.optimal_run(&th, &table).unwrap().report
            );
            let b = b.unwrap().unwrap();
            assert_eq!(b.report, plan.baseline_run(&table).unwrap().unwrap().report);
        }
        // A rank-deficient optimum is the error, whatever the baseline did.
        let plan = CheckPlan::new(&pos, 0.028, &body, EnergyCheckLevel::Quick, false);
        let radial: Vec<f64> = pos.iter().map(|p| p[1].atan2(p[0])).collect();
        let table = plan.table();
        let optimal = plan.optimal_run(&radial, &table);
        let baseline = plan.baseline_run(&table);
        let e = plan.assemble(optimal, baseline).unwrap_err();
        assert!(matches!(e, SimError::RankDeficient { .. }), "{e}");
    }

    #[test]
    fn reference_peaks_at_sixty_percent_of_vmax() {
        let tr = reference();
        let v = tr.sample(0.0).velocity;
        assert!((v[0].hypot(v[1]) - 0.6 * MAX_LINEAR_SPEED).abs() < 1e-12);
    }

    #[test]
    fn line_formations_fall_back_to_a_full_rank_baseline() {
        // Tangential wheels on a line are all perpendicular to it: rank 2.
        let pos = [[-0.15, 0.0], [-0.05, 0.0], [0.05, 0.0], [0.15, 0.0]];
        let th = [0.4, 1.6, 2.7, 0.9];
        let c = check(&pos, &th, 0.1, EnergyCheckLevel::Quick, false);
        let b = c.baseline.unwrap();
        assert_ne!(b.configuration.name, "tangential");
        assert!(b.report.bound_holds && c.optimal.report.bound_holds);
    }

    #[test]
    fn the_dynamic_level_runs_the_dynamic_plant_for_both_configurations() {
        let pos = [
            [0.0, 0.0],
            [0.1, 0.0],
            [0.2, 0.0],
            [0.0, 0.1],
            [0.1, 0.1],
            [0.2, 0.1],
        ];
        use std::f64::consts::{FRAC_PI_3, PI};
        let th = [
            2.0 * FRAC_PI_3,
            0.0,
            FRAC_PI_3,
            FRAC_PI_3,
            PI,
            2.0 * FRAC_PI_3,
        ];
        let c = check(&pos, &th, 0.1, EnergyCheckLevel::Dynamic, false);
        assert_eq!(c.settings.model.name(), "dynamic");
        let (o, b) = (&c.optimal.report, &c.baseline.unwrap().report);
        let (xo, xb) = (o.extras.as_ref().unwrap(), b.extras.as_ref().unwrap());
        assert!(
            xo.electrical_energy > 1.0 && xb.electrical_energy > 1.0,
            "{xo:?} {xb:?}"
        );
        assert_eq!(xo.dock_failures, 0);
        assert!(o.rms_error.x < 2e-3 && o.rms_error.y < 2e-3, "{o:?}");
    }

    #[test]
    fn level_names_parse_back_to_their_level() {
        use crate::command::optimize::energy_check_level;
        for level in [
            EnergyCheckLevel::Quick,
            EnergyCheckLevel::Full,
            EnergyCheckLevel::Dynamic,
        ] {
            assert_eq!(energy_check_level(level.name()).unwrap(), Some(level));
        }
    }

    #[test]
    fn each_level_sets_its_documented_settings() {
        // A wheel radius and lap length unlike the defaults, so every field must be set.
        let (radius, lap) = (0.05, 7.0);
        let default = SimSettings::default();
        assert!(default.record && default.delay > 0.0 && default.saturation);
        let quick = level_settings(EnergyCheckLevel::Quick, radius, lap);
        let full = level_settings(EnergyCheckLevel::Full, radius, lap);
        let dynamic = level_settings(EnergyCheckLevel::Dynamic, radius, lap);
        for s in [&quick, &full, &dynamic] {
            assert!(!s.record);
            assert!((s.max_wheel_speed - MAX_LINEAR_SPEED / radius).abs() < 1e-12);
            assert_eq!(s.dt, default.dt);
        }
        assert_eq!(
            (quick.duration, quick.delay, quick.saturation),
            (lap, 0.0, false)
        );
        assert_eq!(quick.model.name(), "kinematic");
        assert_eq!((full.duration, full.delay), (lap + lap, default.delay));
        assert!(full.saturation);
        assert_eq!((dynamic.duration, dynamic.delay), (lap, default.delay));
        assert_eq!(dynamic.model.name(), "dynamic");
    }

    #[test]
    fn the_time_series_is_kept_only_when_asked() {
        let pos = [[-0.1, 0.0], [0.1, 0.0], [0.0, 0.1]];
        let th = [0.3, 1.9, 3.4];
        for record in [false, true] {
            let c = check(&pos, &th, 0.1, EnergyCheckLevel::Quick, record);
            assert_eq!(c.settings.record, record);
            assert_eq!(c.optimal.trace.is_some(), record);
            assert_eq!(c.baseline.unwrap().trace.is_some(), record);
        }
    }

    #[test]
    fn the_dynamic_level_sizes_its_bodies_by_the_module_diameter() {
        // Modules of 0.12 m side by side, 0.12 m apart (not the default 0.1 m).
        let pos = [
            [0.0, 0.0],
            [0.12, 0.0],
            [0.24, 0.0],
            [0.0, 0.12],
            [0.12, 0.12],
        ];
        let th = [2.1, 0.0, 1.0, 1.0, 3.1];
        let c = check(&pos, &th, 0.12, EnergyCheckLevel::Dynamic, false);
        let PlantModel::Dynamic(d) = &c.settings.model else {
            panic!("{:?}", c.settings.model)
        };
        assert_eq!(d.physics.module_diameter, 0.12);
        assert!(c.optimal.report.extras.is_some());
    }
}
