//! The structure's dynamic plant: the engine's applied command is the wheel-speed setpoints
//! (rad/s) of one control period, handed to a [`DynamicStructure`] that sub-steps its motors,
//! traction and rigid body at the motor rate (500 Hz by default) inside the period.
//!
//! The step record carries the wheel speeds actually reached (their mean over the period), so
//! the energy indicator Σω²Δt and the bound Σω² ≤ σ_max²‖V‖² are evaluated on them with
//! V = M⁺ω exactly as for the kinematic plant, plus the dynamic figures ([`PlantExtras`]).

use super::{PlantExtras, WheelStep};
use crate::physics::{DynamicStructure, ObjectSpec, PhysicsError, PhysicsSettings};
use crate::sim::engine::Plant;
use crate::sim::Structure;

/// A docked structure on the rapier2d dynamic model (one channel per wheel, rad/s).
pub struct DynamicPlant<'a> {
    structure: &'a Structure,
    inner: DynamicStructure,
    zeros: Vec<f64>,
    /// The first error `advance` reported (the run stops moving the plant after it).
    error: Option<PhysicsError>,
}

impl<'a> DynamicPlant<'a> {
    /// The structure at `pose` (m, m, rad), at rest, carrying `payload_mass` kg, with an
    /// optional object on the ground. The bodies take the structure's module diameter and its
    /// docks when it has a body (a formation's), otherwise `physics.module_diameter` and docks
    /// inferred from the module distances.
    pub fn new(
        structure: &'a Structure,
        physics: &PhysicsSettings,
        pose: [f64; 3],
        payload_mass: f64,
        object: Option<ObjectSpec>,
    ) -> Result<DynamicPlant<'a>, PhysicsError> {
        let own;
        let settings = match structure.body() {
            Some(b) => {
                own = PhysicsSettings {
                    module_diameter: b.module_diameter,
                    ..physics.clone()
                };
                &own
            }
            None => physics,
        };
        let inner = DynamicStructure::new(
            structure.positions(),
            structure.headings(),
            structure.wheel_radius(),
            settings,
            pose,
            payload_mass,
            object,
        )?;
        let inner = match structure.body() {
            Some(b) => inner.with_docks(&b.docks)?,
            None => inner,
        };
        Ok(Self::wrap(structure, inner))
    }

    /// A plant over an already built [`DynamicStructure`] whose modules are `structure`'s.
    pub fn wrap(structure: &'a Structure, inner: DynamicStructure) -> DynamicPlant<'a> {
        DynamicPlant {
            structure,
            zeros: vec![0.0; structure.len()],
            inner,
            error: None,
        }
    }

    /// The physics model underneath (totals, dock loads, object pose).
    pub fn physics(&self) -> &DynamicStructure {
        &self.inner
    }

    /// Takes the first error the physics reported during the run, if any.
    pub fn take_error(&mut self) -> Option<PhysicsError> {
        self.error.take()
    }
}

impl Plant for DynamicPlant<'_> {
    type Step = WheelStep;

    fn pose(&self) -> [f64; 3] {
        self.inner.pose()
    }

    fn blank_step(&self) -> WheelStep {
        let n = self.structure.len();
        WheelStep {
            extras: Some(PlantExtras {
                currents: vec![0.0; n],
                slip_speeds: vec![0.0; n],
                ..PlantExtras::default()
            }),
            ..WheelStep::new(n)
        }
    }

    fn step(&mut self, applied: Option<&[f64]>, dt: f64, out: &mut WheelStep) {
        let setpoints = applied.unwrap_or(&self.zeros);
        let step = if self.error.is_some() {
            None
        } else {
            match self.inner.advance(setpoints, dt) {
                Ok(s) => Some(s),
                Err(e) => {
                    self.error = Some(e);
                    None
                }
            }
        };
        let x = out.extras.get_or_insert_with(PlantExtras::default);
        let Some(step) = step else {
            out.wheels.fill(0.0);
            out.power = 0.0;
            out.twist = [0.0; 3];
            *x = PlantExtras::default();
            return;
        };
        out.wheels.copy_from_slice(&step.wheel_speeds);
        out.power = out.wheels.iter().map(|w| w * w).sum();
        out.twist = self.structure.twist(&out.wheels);
        x.figures = step.figures;
        x.currents.clear();
        x.currents.extend_from_slice(self.inner.currents());
        // Slip at the end of the period: R ω_i minus the contact's ground speed along e_i,
        // which is R (M V_body)_i.
        x.slip_speeds.resize(self.structure.len(), 0.0);
        self.structure
            .wheel_speeds(self.inner.twist(), &mut x.slip_speeds);
        let r = self.structure.wheel_radius();
        for (s, w) in x.slip_speeds.iter_mut().zip(self.inner.wheel_speeds()) {
            *s = r * (w - *s);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::structure::tests::rectangle;

    #[test]
    fn the_record_carries_the_reached_speeds_and_the_dynamic_figures() {
        let s = rectangle();
        let physics = PhysicsSettings::default();
        let mut p = DynamicPlant::new(&s, &physics, [0.0; 3], 0.0, None).unwrap();
        let mut rec = p.blank_step();
        p.step(None, 0.01, &mut rec);
        assert_eq!(p.pose(), [0.0; 3]);
        let mut w = vec![0.0; 6];
        s.wheel_speeds([0.02, 0.0, 0.0], &mut w);
        for _ in 0..200 {
            p.step(Some(&w), 0.01, &mut rec);
        }
        // After 2 s the motors have reached their setpoints and the body moves at 0.02 m/s.
        for (a, b) in rec.wheels.iter().zip(&w) {
            assert!((a - b).abs() < 0.01 * b.abs().max(0.1), "{a} vs {b}");
        }
        assert!((rec.twist[0] - 0.02).abs() < 1e-3, "{:?}", rec.twist);
        assert!(p.pose()[0] > 0.03 && p.pose()[0] < 0.04, "{:?}", p.pose());
        let x = rec.extras.as_ref().unwrap();
        let f = &x.figures;
        assert!(
            f.electrical_energy > 0.0 && f.copper_loss > 0.0 && f.copper_loss < f.electrical_energy
        );
        assert_eq!(f.wheel_substeps, 6 * 5);
        assert!(x.slip_speeds.iter().all(|v| v.abs() < 1e-3), "{x:?}");
        assert!(x.currents.iter().any(|i| i.abs() > 0.01));
        // A control period that is not whole motor periods is an error, kept for the caller.
        p.step(Some(&w), 0.003, &mut rec);
        assert!(p.take_error().is_some() && rec.power == 0.0);
    }
}
