//! Energy figures that do not depend on a path: the worst case σ_max² and the direction sweep.
//!
//! Driving the structure with twist V for time Δt costs Σω² Δt = VᵀMᵀMV Δt (the paper's indicator),
//! so at unit translation speed in direction φ it costs e(φ) = uᵀ A u per second, u = (cos φ, sin φ),
//! where A is the translational 2×2 block of MᵀM; rotating at unit rate costs (MᵀM)₃₃ per second.
//! Since tr A = n/R² for every heading vector, max_φ e(φ) ≥ n/(2R²), with equality exactly when A is
//! isotropic, which a floor optimum achieves.

use super::engine::{Observer, StepView};
use super::plant::{PlantExtras, WheelStep};
use super::stats::peak_magnitude;
use super::Structure;
use crate::math;
use crate::physics::EnergyLedger;

/// The energy account of a structure run: E = Σ Σω² Δt and the bound Σω² ≤ σ_max²‖V‖² checked at
/// every step on the wheel speeds the plant reached and the twist V = M⁺ω they produce.
#[derive(Debug, Clone, PartialEq)]
pub struct EnergyAccount {
    /// σ_max(M)², 1/m² for translation.
    pub sigma_max_sq: f64,
    /// E so far, rad²/s.
    pub energy: f64,
    /// min over steps of σ_max²‖V‖² − Σω², rad²/s² (+∞ before the first step).
    pub min_slack: f64,
    /// min over steps with V ≠ 0 of the slack relative to σ_max²‖V‖² (1 when none moved).
    pub min_relative_slack: f64,
    /// Relative tolerance of the bound ([`super::bound_tolerance`] of cond(M)).
    pub tolerance: f64,
    /// Steps where the bound failed by more than rounding (`tolerance`, relative).
    pub violations: usize,
    /// Largest |ω_i| reached, rad/s.
    pub max_wheel_speed: f64,
    /// Totals of a dynamic plant's extras (None until a step reports some).
    pub extras: Option<ExtrasTotals>,
}

impl EnergyAccount {
    /// An empty account for a structure with σ_max² = `sigma_max_sq` (1/m²) and cond(M) = `cond`.
    pub fn new(sigma_max_sq: f64, cond: f64) -> EnergyAccount {
        EnergyAccount {
            sigma_max_sq,
            tolerance: super::bound_tolerance(cond),
            energy: 0.0,
            min_slack: f64::INFINITY,
            min_relative_slack: 1.0,
            violations: 0,
            max_wheel_speed: 0.0,
            extras: None,
        }
    }
}

impl EnergyAccount {
    /// Adds one step of `dt` (s): the twist V (structure frame) the wheels produced, their Σω²
    /// (`power`, rad²/s²) and the `wheels` speeds reached (rad/s; none before the first command).
    #[inline]
    pub fn add(&mut self, v: [f64; 3], power: f64, wheels: &[f64], dt: f64) {
        let bound = self.sigma_max_sq * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        let slack = bound - power;
        self.min_slack = self.min_slack.min(slack);
        if bound > 0.0 {
            self.min_relative_slack = self.min_relative_slack.min(slack / bound);
        }
        if slack < -self.tolerance * bound.max(f64::MIN_POSITIVE) {
            self.violations += 1;
        }
        self.energy += power * dt;
        self.max_wheel_speed = wheels
            .iter()
            .fold(self.max_wheel_speed, |m, &w| peak_magnitude(m, w));
    }
}

impl Observer<WheelStep> for EnergyAccount {
    #[inline]
    fn observe(&mut self, step: &StepView<'_, WheelStep>) {
        let rec = step.plant;
        self.add(rec.twist, rec.power, &rec.wheels, step.dt);
        if let Some(x) = &rec.extras {
            self.extras.get_or_insert_with(ExtrasTotals::default).add(x);
        }
    }
}

/// Run totals of a dynamic plant's [`PlantExtras`].
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ExtrasTotals {
    /// Electrical energy drawn, J.
    pub electrical_energy: f64,
    /// Copper loss energy, J.
    pub copper_loss_energy: f64,
    /// Largest |current| of any wheel, A.
    pub peak_current: f64,
    /// Largest slip speed of any wheel, m/s.
    pub max_slip_speed: f64,
    /// Wheel-substeps spent sliding, count.
    pub slipped_wheel_substeps: usize,
    /// Wheel-substeps simulated, count.
    pub wheel_substeps: usize,
    /// Docks that broke during the run.
    pub dock_failures: usize,
    /// The run's energy ledger, J (sum of the periods').
    pub ledger: EnergyLedger,
}

impl ExtrasTotals {
    /// Adds one control period's figures.
    pub fn add(&mut self, x: &PlantExtras) {
        let x = &x.figures;
        self.electrical_energy += x.electrical_energy;
        self.copper_loss_energy += x.copper_loss;
        self.peak_current = self.peak_current.max(x.max_current);
        self.max_slip_speed = self.max_slip_speed.max(x.max_slip_speed);
        self.slipped_wheel_substeps += x.slipped_wheel_substeps;
        self.wheel_substeps += x.wheel_substeps;
        self.dock_failures += x.dock_failures;
        self.ledger = self.ledger.plus(&x.energy);
    }

    /// Share of wheel-substeps spent sliding (0..1; 0 before any).
    pub fn slip_fraction(&self) -> f64 {
        if self.wheel_substeps == 0 {
            0.0
        } else {
            self.slipped_wheel_substeps as f64 / self.wheel_substeps as f64
        }
    }
}

/// Energy per second of driving at unit speed (rad²/s per (m/s)², or per (rad/s)² for rotation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirectionSweep {
    /// Number of sampled translation directions, evenly spaced over [0, 2π).
    pub directions: usize,
    /// Largest sampled translation energy rate, rad²/s per (m/s)².
    pub translation_max: f64,
    /// Direction of the largest sample (the first of equal ones), rad (structure frame).
    pub translation_max_direction: f64,
    /// Mean over the samples, rad²/s per (m/s)² (equals n/(2R²) for any headings).
    pub translation_mean: f64,
    /// Exact maximum over all directions: λ_max of the translational block A.
    pub translation_max_exact: f64,
    /// Energy rate of a pure rotation at unit rate, rad²/s per (rad/s)².
    pub rotation: f64,
}

/// Σω² for the structure-frame twist `v` (rad²/s²).
pub fn power(structure: &Structure, v: [f64; 3]) -> f64 {
    structure
        .rows()
        .iter()
        .map(|m| {
            let w = m[0] * v[0] + m[1] * v[1] + m[2] * v[2];
            w * w
        })
        .sum()
}

/// Samples unit-speed translation in `directions` directions and unit-rate rotation.
pub fn direction_sweep(structure: &Structure, directions: usize) -> DirectionSweep {
    let directions = directions.max(1);
    let mut max = f64::NEG_INFINITY;
    let mut arg = 0.0;
    let mut sum = 0.0;
    for k in 0..directions {
        let phi = std::f64::consts::TAU * k as f64 / directions as f64;
        let (s, c) = math::sin_cos(phi);
        let e = power(structure, [c, s, 0.0]);
        sum += e;
        if e > max {
            max = e;
            arg = phi;
        }
    }
    let (mut a, mut b, mut d) = (0.0, 0.0, 0.0);
    for m in structure.rows() {
        a += m[0] * m[0];
        b += m[0] * m[1];
        d += m[1] * m[1];
    }
    let exact = 0.5 * (a + d) + (0.25 * (a - d) * (a - d) + b * b).sqrt();
    DirectionSweep {
        directions,
        translation_max: max,
        translation_max_direction: arg,
        translation_mean: sum / directions as f64,
        translation_max_exact: exact,
        rotation: power(structure, [0.0, 0.0, 1.0]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn view(rec: &WheelStep) -> StepView<'_, WheelStep> {
        StepView {
            k: 0,
            t: 0.0,
            dt: 0.5,
            reference: [0.0; 3],
            pose: [0.0; 3],
            error: [0.0; 3],
            applied: Some(&rec.wheels),
            saturated: false,
            plant: rec,
        }
    }

    #[test]
    fn the_account_sums_energy_checks_the_bound_and_adds_extras() {
        let mut a = EnergyAccount::new(2.0, 1.0);
        let mut rec = WheelStep::new(2);
        rec.wheels = vec![1.0, -1.0];
        rec.power = 2.0;
        rec.twist = [1.0, 0.0, 0.0];
        a.observe(&view(&rec));
        assert_eq!((a.energy, a.min_slack, a.violations), (1.0, 0.0, 0));
        assert_eq!(a.max_wheel_speed, 1.0);
        assert!(a.extras.is_none());
        // A step above the bound (a dynamic plant's wheels off the range of M) is counted.
        rec.power = 3.0;
        rec.extras = Some(PlantExtras {
            figures: crate::physics::PeriodFigures {
                electrical_energy: 2.0,
                copper_loss: 0.5,
                max_current: 0.75,
                max_slip_speed: 0.01,
                slipped_wheel_substeps: 3,
                wheel_substeps: 10,
                dock_failures: 1,
                energy: EnergyLedger {
                    slip: 0.25,
                    ..EnergyLedger::default()
                },
            },
            currents: vec![0.5, -0.75],
            slip_speeds: vec![0.01, 0.0],
        });
        a.observe(&view(&rec));
        assert_eq!((a.energy, a.min_slack, a.violations), (2.5, -1.0, 1));
        assert_eq!(a.min_relative_slack, -0.5);
        let x = a.extras.unwrap();
        assert_eq!((x.electrical_energy, x.copper_loss_energy), (2.0, 0.5));
        assert_eq!(
            (x.peak_current, x.max_slip_speed, x.dock_failures),
            (0.75, 0.01, 1)
        );
        assert_eq!(x.slip_fraction(), 0.3);
        assert_eq!(x.ledger.slip, 0.25);
    }

    #[test]
    fn sweep_mean_is_n_over_2r2_and_max_is_the_block_eigenvalue() {
        let pos = [
            [0.1, 0.0],
            [0.0, 0.1],
            [-0.1, 0.0],
            [0.0, -0.1],
            [0.05, 0.05],
        ];
        let th = [0.2, 0.9, 2.0, 2.9, 1.4];
        let s = Structure::new(&pos, &th, 0.028).unwrap();
        let d = direction_sweep(&s, 3600);
        let floor = 5.0 / (2.0 * 0.028 * 0.028);
        assert!((d.translation_mean - floor).abs() < 1e-9 * floor);
        assert!(d.translation_max <= d.translation_max_exact * (1.0 + 1e-12));
        assert!(d.translation_max >= d.translation_max_exact * (1.0 - 1e-5));
        assert!(d.translation_max_exact >= floor);
        // Rotation: Σ (r_x sin θ − r_y cos θ)² / R².
        let rot: f64 = pos
            .iter()
            .zip(th)
            .map(|(r, t)| ((r[0] * t.sin() - r[1] * t.cos()) / 0.028).powi(2))
            .sum();
        assert!((d.rotation - rot).abs() < 1e-9 * rot);
        // And nothing exceeds σ_max².
        assert!(d.translation_max_exact <= s.sigma_max_sq() * (1.0 + 1e-12));
        assert!(d.rotation <= s.sigma_max_sq() * (1.0 + 1e-12));
    }

    fn step(power: f64, twist: [f64; 3]) -> WheelStep {
        let mut rec = WheelStep::new(2);
        rec.wheels = vec![0.25, -0.5];
        rec.power = power;
        rec.twist = twist;
        rec
    }

    #[test]
    fn the_bound_uses_every_twist_component() {
        let mut a = EnergyAccount::new(3.0, 1.0);
        assert_eq!(a.tolerance, crate::sim::bound_tolerance(1.0));
        // No component is 2, where x·x = x + x.
        let v = [0.5, -1.5, 3.0];
        let bound = 3.0 * v.iter().map(|x| x * x).sum::<f64>();
        a.observe(&view(&step(40.0, v)));
        assert_eq!(a.min_slack, bound - 40.0);
        assert_eq!(a.min_relative_slack, (bound - 40.0) / bound);
        assert_eq!((a.violations, a.energy), (1, 20.0));
    }

    #[test]
    fn a_violation_is_a_slack_strictly_beyond_the_relative_tolerance() {
        let mut a = EnergyAccount::new(2.0, 1.0);
        a.tolerance = 0.25;
        // Bound 2·(1 + 1) = 4, so the limit is a slack of −0.25·4 = −1.
        for (power, violations) in [(5.0, 0), (4.5, 0), (6.0, 1), (5.0, 1)] {
            a.observe(&view(&step(power, [1.0, 1.0, 0.0])));
            assert_eq!(a.violations, violations, "power {power}");
        }
        assert_eq!(a.min_slack, -2.0);
    }

    #[test]
    fn a_still_twist_adds_no_relative_slack_and_counts_turning_wheels() {
        let mut a = EnergyAccount::new(2.0, 1.0);
        a.observe(&view(&step(0.0, [0.0; 3])));
        assert_eq!((a.min_relative_slack, a.violations), (1.0, 0));
        a.observe(&view(&step(0.5, [0.0; 3])));
        assert_eq!((a.min_relative_slack, a.violations), (1.0, 1));
        assert_eq!(a.min_slack, -0.5);
    }

    #[test]
    fn no_substeps_means_no_slip() {
        assert_eq!(ExtrasTotals::default().slip_fraction(), 0.0);
    }

    #[test]
    fn power_is_the_sum_of_squared_wheel_speeds() {
        let pos = [[0.1, -0.05], [-0.2, 0.3], [0.0, 0.1], [0.07, 0.02]];
        let th = [0.3, 2.0, -1.0, 0.8];
        let s = Structure::new(&pos, &th, 0.028).unwrap();
        let v = [0.04, -0.02, 0.5];
        let mut w = [0.0; 4];
        crate::kinematics::wheel_speeds(&pos, &th, 0.028, v, &mut w);
        let want: f64 = w.iter().map(|x| x * x).sum();
        assert!(
            (power(&s, v) - want).abs() < 1e-12 * want,
            "{} {want}",
            power(&s, v)
        );
    }

    #[test]
    fn the_sweep_reports_the_first_of_equal_largest_samples() {
        // Wheels near the x axis: at φ = π each wheel speed is exactly the negated one at φ = 0
        // (sin π·m_y is below half an ulp of m_x), so the two samples tie bit for bit.
        let pos = [[0.1, 0.0], [-0.1, 0.05], [0.0, -0.1]];
        let s = Structure::new(&pos, &[0.3, -0.3, 0.2], 0.028).unwrap();
        let (e0, e_pi) = (power(&s, [1.0, 0.0, 0.0]), power(&s, [-1.0, PI.sin(), 0.0]));
        assert_eq!(e0, e_pi);
        let d = direction_sweep(&s, 2);
        assert_eq!((d.translation_max, d.translation_max_direction), (e0, 0.0));
        assert_eq!(direction_sweep(&s, 0).directions, 1);
    }
}
