//! The time series of a structure run and its CSV form.

use super::engine::{self, Observer, StepView};
use super::plant::{PeriodFigures, WheelStep};
use crate::physics::ledger::{destinations, EnergyLedger, STEP_DESTINATIONS};

/// The per-step energy columns of a dynamic run (J over the step): supply input, copper loss,
/// drivetrain loss, rim work, slip loss, rolling loss, named as the reports' JSON keys.
pub fn energy_columns() -> [&'static str; STEP_DESTINATIONS] {
    let all = destinations(0.0, 0.0, &EnergyLedger::default());
    std::array::from_fn(|k| all[k].0)
}

/// One step's values of [`energy_columns`], J.
fn energy_row(f: &PeriodFigures) -> [f64; STEP_DESTINATIONS] {
    let all = destinations(f.electrical_energy, f.copper_loss, &f.energy);
    std::array::from_fn(|k| all[k].1)
}

/// The time series of a simulation, one entry per control step.
#[derive(Debug, Clone, Default)]
pub struct SimTrace {
    /// Number of wheels n.
    pub n: usize,
    /// Step start times, s.
    pub t: Vec<f64>,
    /// Reference pose (x, y, ψ) at t, world frame.
    pub reference: Vec<[f64; 3]>,
    /// Actual pose at t, world frame.
    pub pose: Vec<[f64; 3]>,
    /// Tracking error reference − pose (ψ wrapped).
    pub error: Vec<[f64; 3]>,
    /// Twist the wheels produce during the step, V = M⁺Ω, structure frame (m/s, m/s, rad/s).
    pub twist: Vec<[f64; 3]>,
    /// Wheel speeds reached during the step, rad/s, row-major (step, wheel).
    pub wheels: Vec<f64>,
    /// Σ_i ω_i² during the step, rad²/s².
    pub power: Vec<f64>,
    /// Whether the applied command was scaled down by the saturation.
    pub saturated: Vec<bool>,
    /// Motor current per wheel at the end of each step, A, row-major (dynamic model only; empty otherwise).
    pub currents: Vec<f64>,
    /// Slip speed per wheel at the end of each step, m/s, row-major (dynamic model only; empty otherwise).
    pub slips: Vec<f64>,
    /// The step's [`energy_columns`], J (dynamic model only; empty otherwise).
    pub energy: Vec<[f64; STEP_DESTINATIONS]>,
}

impl SimTrace {
    /// An empty trace for `n` wheels with room for `steps` steps.
    pub(crate) fn with_capacity(n: usize, steps: usize) -> SimTrace {
        SimTrace {
            n,
            t: Vec::with_capacity(steps),
            reference: Vec::with_capacity(steps),
            pose: Vec::with_capacity(steps),
            error: Vec::with_capacity(steps),
            twist: Vec::with_capacity(steps),
            wheels: Vec::with_capacity(steps * n),
            power: Vec::with_capacity(steps),
            saturated: Vec::with_capacity(steps),
            currents: Vec::new(),
            slips: Vec::new(),
            energy: Vec::new(),
        }
    }

    /// Wheel speeds of step `k` (rad/s).
    pub fn wheels_at(&self, k: usize) -> &[f64] {
        &self.wheels[k * self.n..(k + 1) * self.n]
    }

    /// Whether the trace has the dynamic model's per-wheel currents and slip speeds.
    pub fn has_dynamics(&self) -> bool {
        !self.currents.is_empty()
    }

    /// CSV with header `t,x_ref,y_ref,psi_ref,x,y,psi,e_x,e_y,e_psi,vx,vy,wz,w0..w{n-1},sum_w2,saturated`
    /// (then `i0..i{n-1}` in A, `slip0..slip{n-1}` in m/s and the step's [`energy_columns`] in J
    /// under the dynamic model); numbers in
    /// shortest round-trip form, so the energy and bound can be rechecked exactly.
    pub fn to_csv(&self) -> String {
        use std::fmt::Write;
        let mut s = String::with_capacity(self.t.len() * (16 + self.n) * 12);
        s.push_str("t,x_ref,y_ref,psi_ref,x,y,psi,e_x,e_y,e_psi,vx,vy,wz");
        for i in 0..self.n {
            let _ = write!(s, ",w{i}");
        }
        s.push_str(",sum_w2,saturated");
        let dynamic = self.has_dynamics();
        if dynamic {
            for prefix in ["i", "slip"] {
                for i in 0..self.n {
                    let _ = write!(s, ",{prefix}{i}");
                }
            }
            for name in energy_columns() {
                let _ = write!(s, ",{name}");
            }
        }
        s.push('\n');
        for k in 0..self.t.len() {
            let row = [&self.reference[k], &self.pose[k], &self.error[k]];
            let rest = self.twist[k].iter().chain(self.wheels_at(k));
            engine::write_csv_row(&mut s, self.t[k], row, rest);
            let _ = write!(s, ",{},{}", self.power[k], u8::from(self.saturated[k]));
            if dynamic {
                let row = k * self.n..(k + 1) * self.n;
                let energy = &self.energy[k];
                for v in self.currents[row.clone()]
                    .iter()
                    .chain(&self.slips[row])
                    .chain(energy)
                {
                    let _ = write!(s, ",{v}");
                }
            }
            s.push('\n');
        }
        s
    }
}

impl Observer<WheelStep> for SimTrace {
    #[inline]
    fn observe(&mut self, s: &StepView<'_, WheelStep>) {
        self.t.push(s.t);
        self.reference.push(s.reference);
        self.pose.push(s.pose);
        self.error.push(s.error);
        self.twist.push(s.plant.twist);
        self.wheels.extend_from_slice(&s.plant.wheels);
        self.power.push(s.plant.power);
        self.saturated.push(s.saturated);
        if let Some(x) = &s.plant.extras {
            self.currents.extend_from_slice(&x.currents);
            self.slips.extend_from_slice(&x.slip_speeds);
            self.energy.push(energy_row(&x.figures));
        }
    }
}
