//! Which plant a structure run drives: the kinematic model (wheels reach their setpoints at once,
//! the body moves with V = M⁺Ω) or the dynamic model (rapier2d rigid body, wheel traction with
//! slip, DC motors under a 500 Hz speed loop, magnetic docks; see [`crate::physics`]).
//!
//! Two rules differ under the dynamic model, and both are decided here:
//! - **saturation**: the structure controller's scale-all-wheels rule (|ω_i| ≤ ω_max) is off by
//!   default, because the motors saturate on their own (the supply voltage limits the speed
//!   loop); [`DynamicModel::scale_wheels`] turns the rule back on;
//! - **payload**: `payload_mass` is a mass carried on the structure (it adds mass, inertia and
//!   wheel normal force), not the kinematic model's invented first-order lag.

use crate::physics::{ObjectSpec, PhysicsError, PhysicsSettings};

/// The plant model of a structure run.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum PlantModel {
    /// Wheels reach their setpoints at once; V = M⁺Ω integrated exactly (the default).
    #[default]
    Kinematic,
    /// The rapier2d dynamic model with these settings.
    Dynamic(Box<DynamicModel>),
}

/// The dynamic model's settings: the physics constants and an optional object on the ground.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct DynamicModel {
    /// Every constant of the physics (SI units).
    pub physics: PhysicsSettings,
    /// A free body on the ground the modules may touch (aggregate's transport stage), if any.
    pub object: Option<ObjectSpec>,
    /// Apply the scale-all-wheels saturation on top of the motors' voltage limit (default off).
    pub scale_wheels: bool,
}

impl PlantModel {
    /// The dynamic model with default physics and no object.
    pub fn dynamic() -> PlantModel {
        PlantModel::Dynamic(Box::default())
    }

    /// The dynamic model with these physics settings (no object).
    pub fn dynamic_with(physics: PhysicsSettings) -> PlantModel {
        PlantModel::Dynamic(Box::new(DynamicModel {
            physics,
            ..DynamicModel::default()
        }))
    }

    /// The same model for modules of diameter `module_diameter` (m): the dynamic model's bodies
    /// and docks take the formation's size (its physics file's `module_diameter` is replaced);
    /// the kinematic model has no size.
    pub fn with_module_diameter(self, module_diameter: f64) -> PlantModel {
        match self {
            PlantModel::Kinematic => PlantModel::Kinematic,
            PlantModel::Dynamic(mut d) => {
                d.physics.module_diameter = module_diameter;
                PlantModel::Dynamic(d)
            }
        }
    }

    /// The name used on the command line and in reports: "kinematic" or "dynamic".
    pub fn name(&self) -> &'static str {
        match self {
            PlantModel::Kinematic => "kinematic",
            PlantModel::Dynamic(_) => "dynamic",
        }
    }

    /// Parses a `--model` value ("kinematic" or "dynamic"); `physics` overrides the defaults.
    pub fn parse(name: &str, physics: Option<PhysicsSettings>) -> Result<PlantModel, String> {
        match name {
            "kinematic" if physics.is_none() => Ok(PlantModel::Kinematic),
            "kinematic" => Err("--physics needs --model dynamic".into()),
            "dynamic" => Ok(PlantModel::dynamic_with(physics.unwrap_or_default())),
            other => Err(format!("unknown model {other:?} (kinematic or dynamic)")),
        }
    }

    /// The dynamic model's settings, if this is the dynamic model.
    pub fn dynamic_settings(&self) -> Option<&DynamicModel> {
        match self {
            PlantModel::Kinematic => None,
            PlantModel::Dynamic(d) => Some(d),
        }
    }

    /// Whether the scale-all-wheels saturation applies when the run asks for it.
    pub fn scales_wheels(&self) -> bool {
        self.dynamic_settings().is_none_or(|d| d.scale_wheels)
    }

    /// Checks the model against the run's control period `dt` (s): the physics settings and a
    /// whole number of motor periods per control period (the carried payload's limit is checked
    /// when the plant is built, against its module count).
    pub fn validate(&self, dt: f64) -> Result<(), PhysicsError> {
        let Some(d) = self.dynamic_settings() else {
            return Ok(());
        };
        d.physics.validate()?;
        d.physics
            .motor_steps(dt)
            .map_err(|message| PhysicsError::Setting {
                field: "motor_rate".into(),
                message,
            })?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_validate() {
        assert_eq!(
            PlantModel::parse("kinematic", None),
            Ok(PlantModel::Kinematic)
        );
        let d = PlantModel::parse("dynamic", None).unwrap();
        assert_eq!(d.name(), "dynamic");
        assert!(!d.scales_wheels() && PlantModel::Kinematic.scales_wheels());
        assert!(PlantModel::parse("kinematic", Some(PhysicsSettings::default())).is_err());
        assert!(PlantModel::parse("rigid", None).is_err());
        d.validate(0.01).unwrap();
        d.validate(0.004).unwrap();
        assert!(matches!(
            d.validate(0.003),
            Err(PhysicsError::Setting { .. })
        ));
        PlantModel::Kinematic.validate(0.003).unwrap();
    }
}
