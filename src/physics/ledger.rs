//! What a run reports: per-control-period figures, cumulative totals and the energy ledger.
//!
//! The ledger closes exactly, step by step, because every term is evaluated at the same
//! end-of-step state the backward-Euler motor step uses (ω⁺ and I = (u − k G ω⁺)/R_a):
//!
//! ```text
//! electrical  = copper + gearbox + viscous + wheel_kinetic + wheel_numerical + slip + traction_work
//! u I h         I²R_a h  (1−η)kGIω⁺h  bω⁺²h   ΔΣ½Jω²         Σ½J(ω⁺−ω)²        F s h  F (j·V⁺) h
//! ```
//!
//! `wheel_numerical` is the dissipation backward Euler adds (zero in the limit h → 0), and
//! `slip` = F·(Rω⁺ − e·u) ≥ 0 the power lost where the tyre slides. `traction_work` is
//! what the wheels deliver to the body; on the body side it becomes kinetic energy, rolling
//! resistance (`lateral_loss`), work on the object through contacts, and the integrator's own
//! dissipation.
//!
//! Grouped by where the joules go (the reports' keys):
//!
//! ```text
//! electrical = copper + drivetrain + rim work + stored + numerical
//!   drivetrain = gearbox + viscous             (motor, gearbox and axle friction)
//!   stored     = wheel_kinetic                 (rotor and wheel kinetic energy, reflected)
//!   numerical  = wheel_numerical
//! rim work   = slip + rolling + structure work  (= ∫ Σ R F_i ω_i dt)
//!   rolling    = lateral_loss
//!   structure  = traction_work − lateral_loss  (ΔKE of the body, work on the object, the
//!                                               body integrator's dissipation)
//! ```

/// Cumulative energies of a run, J (all ≥ 0 except the kinetic changes and the gearbox term when back-driven).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct EnergyLedger {
    /// ∫ Σ u_i I_i dt, J: energy drawn from the supply (negative parts are regenerated).
    pub electrical: f64,
    /// ∫ Σ I_i² R_a dt, J.
    pub copper: f64,
    /// ∫ Σ (1 − η) k G I_i ω_i dt, J: gearbox loss.
    pub gearbox: f64,
    /// ∫ Σ b ω_i² dt, J: viscous loss at the axles.
    pub viscous: f64,
    /// Σ ½ J ω_i² now minus at the start, J.
    pub wheel_kinetic: f64,
    /// Σ ½ J (ω⁺ − ω)² over the steps, J: backward Euler's numerical dissipation in the wheels.
    pub wheel_numerical: f64,
    /// ∫ Σ F_i s_i dt, J: lost to tyre slip.
    pub slip: f64,
    /// ∫ Σ F_i (e_i·u_i) dt, J: traction work delivered to the structure.
    pub traction_work: f64,
    /// ∫ Σ −L_i (n_i·u_i) dt, J: lost to the rollers' rolling resistance.
    pub lateral_loss: f64,
    /// Kinetic energy of the structure body now minus at the start, J.
    pub body_kinetic: f64,
    /// Σ ½ ΔVᵀ M ΔV over the steps, J: the body integrator's dissipation (ΔV the step's twist change).
    pub body_numerical: f64,
    /// ∫ −(F·v + τ ω) dt of the object's ground friction, J.
    pub object_friction: f64,
}

impl EnergyLedger {
    /// The motor-side balance electrical − (every wheel-side term), J: zero up to rounding.
    pub fn wheel_residual(&self) -> f64 {
        self.electrical
            - (self.copper
                + self.gearbox
                + self.viscous
                + self.wheel_kinetic
                + self.wheel_numerical
                + self.slip
                + self.traction_work)
    }

    /// The body-side balance traction work − rolling loss − (ΔKE + numerical), J: the work of
    /// the object's contacts on the structure (zero without an object, up to rounding).
    pub fn body_residual(&self) -> f64 {
        self.traction_work - self.lateral_loss - self.body_kinetic - self.body_numerical
    }

    /// Mechanical work at the wheel rims ∫ Σ R F_i ω_i dt = slip + traction work, J.
    pub fn rim_work(&self) -> f64 {
        self.slip + self.traction_work
    }

    /// Motor, gearbox and axle friction: gearbox + viscous loss, J.
    pub fn drivetrain(&self) -> f64 {
        self.gearbox + self.viscous
    }

    /// Work done on the structure net of rolling resistance: traction work − rolling loss, J
    /// (its kinetic-energy change, the work pushing the object, the body integrator's loss).
    pub fn structure_work(&self) -> f64 {
        self.traction_work - self.lateral_loss
    }

    /// The terms of `self` minus those of `earlier`, J: the ledger of the time between.
    pub fn since(&self, earlier: &EnergyLedger) -> EnergyLedger {
        self.zip(earlier, |a, b| a - b)
    }

    /// The terms of `self` plus those of `other`, J.
    pub fn plus(&self, other: &EnergyLedger) -> EnergyLedger {
        self.zip(other, |a, b| a + b)
    }

    fn zip(&self, o: &EnergyLedger, f: impl Fn(f64, f64) -> f64) -> EnergyLedger {
        EnergyLedger {
            electrical: f(self.electrical, o.electrical),
            copper: f(self.copper, o.copper),
            gearbox: f(self.gearbox, o.gearbox),
            viscous: f(self.viscous, o.viscous),
            wheel_kinetic: f(self.wheel_kinetic, o.wheel_kinetic),
            wheel_numerical: f(self.wheel_numerical, o.wheel_numerical),
            slip: f(self.slip, o.slip),
            traction_work: f(self.traction_work, o.traction_work),
            lateral_loss: f(self.lateral_loss, o.lateral_loss),
            body_kinetic: f(self.body_kinetic, o.body_kinetic),
            body_numerical: f(self.body_numerical, o.body_numerical),
            object_friction: f(self.object_friction, o.object_friction),
        }
    }
}

/// Number of [`destinations`] the per-step CSV carries (the first ones: supply to rolling loss).
pub const STEP_DESTINATIONS: usize = 6;

/// The reports' energy keys and values, J, for supply energy `electrical`, copper loss `copper`
/// and the ledger `e`: electrical, copper, drivetrain, rim work, slip, rolling (the per-step
/// CSV's columns), then structure work, stored wheel energy change and integrator loss.
pub fn destinations(electrical: f64, copper: f64, e: &EnergyLedger) -> [(&'static str, f64); 9] {
    [
        ("electrical_energy_j", electrical),
        ("copper_loss_j", copper),
        ("drivetrain_loss_j", e.drivetrain()),
        ("rim_work_j", e.rim_work()),
        ("slip_loss_j", e.slip),
        ("rolling_loss_j", e.lateral_loss),
        ("structure_work_j", e.structure_work()),
        ("stored_energy_change_j", e.wheel_kinetic),
        ("numerical_loss_j", e.wheel_numerical),
    ]
}

/// What one control period cost and how the wheels and docks fared (a dynamic plant's figures).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PeriodFigures {
    /// ∫ Σ u_i I_i dt over the period, J.
    pub electrical_energy: f64,
    /// ∫ Σ I_i² R_a dt over the period, J.
    pub copper_loss: f64,
    /// Largest |I_i| in the period, A.
    pub max_current: f64,
    /// Largest |slip speed| R ω_i − e_i·u_i in the period, m/s.
    pub max_slip_speed: f64,
    /// Wheel-substeps whose traction was at the Coulomb limit μN (sliding), count.
    pub slipped_wheel_substeps: usize,
    /// Wheel-substeps in the period (wheels × substeps), count.
    pub wheel_substeps: usize,
    /// Docks that failed (first exceeded a limit) during the period, count.
    pub dock_failures: usize,
    /// The period's energy ledger, J (every term over the period).
    pub energy: EnergyLedger,
}

/// Figures of one control period (returned by `DynamicStructure::advance`).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct DynamicStep {
    /// Pose at the end of the period: x, y (m, world) of the structure-frame origin and ψ (rad, unwrapped).
    pub pose: [f64; 3],
    /// Twist at the end of the period in the structure frame: v_x, v_y (m/s) of the origin, ψ̇ (rad/s).
    pub twist: [f64; 3],
    /// Mean actual wheel speeds over the period, rad/s.
    pub wheel_speeds: Vec<f64>,
    /// Energies, peaks, slip and dock counts of the period.
    pub figures: PeriodFigures,
    /// Object pose (x m, y m, angle rad, world) at the end of the period, if there is an object.
    pub object_pose: Option<[f64; 3]>,
}

/// Cumulative figures of a run.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PhysicsTotals {
    /// Simulated time, s.
    pub time: f64,
    /// Physics (motor-loop) steps taken, count.
    pub substeps: usize,
    /// Wheel-substeps, count.
    pub wheel_substeps: usize,
    /// Wheel-substeps at the Coulomb limit, count.
    pub slipped_wheel_substeps: usize,
    /// Largest |I| so far, A.
    pub max_current: f64,
    /// Largest |slip speed| so far, m/s.
    pub max_slip_speed: f64,
    /// Docks failed so far, count.
    pub dock_failures: usize,
    /// Energies, J.
    pub energy: EnergyLedger,
}

impl PhysicsTotals {
    /// Share of wheel-substeps spent sliding, 1.
    pub fn slip_fraction(&self) -> f64 {
        if self.wheel_substeps == 0 {
            0.0
        } else {
            self.slipped_wheel_substeps as f64 / self.wheel_substeps as f64
        }
    }
}
