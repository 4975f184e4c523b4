//! Every number of the dynamic model in one serde struct, with its source.
//!
//! Values marked *paper* come from the paper's Table I; everything else is *ours*: typical
//! datasheet values of a 6 V micro metal gear motor with a 1000:1 gearbox (no-load ≈ 32 rpm at
//! the output, free-run current ≈ 0.1 A, stall ≈ 1.6 A and ≈ 0.88 N·m), rubber on a hard floor,
//! and gains we tuned. The derivations are in the field docs, so a user can replace one value
//! and see which others depend on it.

use std::path::Path;

use serde::{Deserialize, Serialize};

use super::PhysicsError;
use crate::params;

/// All parameters of the dynamic plant (SI units); JSON with unknown fields rejected.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PhysicsSettings {
    /// Mass of one module, kg (paper: 0.253 kg).
    pub module_mass: f64,
    /// Largest carried payload per module, kg (paper: 0.33 kg); a heavier carried payload is an error.
    pub max_payload_per_module: f64,
    /// Docked centre-to-centre distance, m (paper: 0.1 m); modules are disks of this diameter.
    pub module_diameter: f64,
    /// Tensile force one magnetic dock holds, N (paper: 1.29 N).
    pub dock_tensile_limit: f64,
    /// Shear (bending) torque one magnetic dock holds, N·m (paper: 8.39 N·mm = 8.39e-3 N·m).
    pub dock_shear_torque_limit: f64,
    /// Wheel-speed loop and physics step rate, Hz (paper: 500 Hz motor control).
    pub motor_rate: f64,
    /// Gravitational acceleration for the normal forces, m/s² (ours: 9.81).
    pub gravity: f64,
    /// Wheel–ground Coulomb friction coefficient μ, 1 (ours: 0.8, rubber tyre on a hard floor).
    pub wheel_friction: f64,
    /// Superseded by `traction_stiffness` and no longer read by the traction law, m/s (kept so
    /// settings files that set it still parse; it must still be > 0). It was the slip speed at
    /// which μN developed, which made the small-slip stiffness μN/this fall with μ.
    pub traction_slip_speed: f64,
    /// Small-slip traction stiffness per newton of wheel load, N/(m/s) per N = s/m (ours: 160):
    /// traction F = traction_stiffness · N · s below the Coulomb cap μN, for slip speed s (m/s).
    /// A property of the tyre, independent of μ. 160 s/m is the former law's slope at the default
    /// μ = 0.8 (0.8 / 5 mm/s), so μ = 0.8 runs keep their creep; in tyre terms it is a
    /// longitudinal slip stiffness of 8 per unit slip ratio per unit load at 0.05 m/s (car tyres
    /// measure 10–20; a small hard-rubber wheel is softer).
    pub traction_stiffness: f64,
    /// Rolling-resistance coefficient of the passive rollers across the drive direction, 1 (ours: 0.01).
    pub rolling_resistance: f64,
    /// Lateral speed below which the rollers' resistance is regularized (linear), m/s (ours: 1 mm/s).
    pub rolling_speed_scale: f64,
    /// Motor supply voltage, the only saturation of the speed loop, V (ours: 6 V motor).
    pub supply_voltage: f64,
    /// Armature resistance R_a, Ω (ours: 6 V / 1.6 A stall current = 3.75 Ω).
    pub armature_resistance: f64,
    /// Torque constant k_t, N·m/A, equal to the back-EMF constant k_e in V·s/rad (ours: (6 V − 0.1 A·3.75 Ω) / 3351 rad/s no-load motor speed = 1.68e-3).
    pub torque_constant: f64,
    /// Gearbox reduction G, motor turns per wheel turn, 1 (ours: 1000:1).
    pub gear_ratio: f64,
    /// Gearbox efficiency η: the share of motor torque reaching the wheel, 1 (ours: 0.33 = datasheet stall torque 0.88 N·m / ideal G·k_t·I_stall 2.69 N·m).
    pub gearbox_efficiency: f64,
    /// Rotor inertia at the motor shaft, kg·m² (ours: 1e-8, a 10 mm brushed motor; reflected to the wheel it is ×G² = 0.01 kg·m²).
    pub rotor_inertia: f64,
    /// Omni-wheel inertia about its axle, kg·m² (ours: 8e-6, a 20 g wheel of radius 0.028 m taken as a disk).
    pub wheel_inertia: f64,
    /// Viscous friction at the wheel axle b, N·m·s/rad (ours: 0.0165, the 0.1 A free-run current's torque at no-load speed).
    pub viscous_friction: f64,
    /// Proportional gain of the wheel-speed PI loop, V per rad/s (ours: 2.0).
    pub speed_kp: f64,
    /// Integral gain of the wheel-speed PI loop, V per rad (ours: 40; with speed_kp a ≈ 24 rad/s, ζ ≈ 1.1 loop).
    pub speed_ki: f64,
    /// Coulomb friction coefficient between a module and the object, 1 (ours: 0.3).
    pub contact_friction: f64,
    /// Carried payload's centre offset from the centroid of the module centres, structure frame,
    /// [x, y] m (ours: [0, 0], centred). The payload is the modules' footprint shifted by this.
    pub payload_offset: [f64; 2],
    /// Height of the centre of mass above the ground, m (ours: 0.03, half a module's height):
    /// accelerating by a shifts the wheel loads as if the centre of mass moved by −(h/g)·a.
    pub com_height: f64,
    /// Translational stiffness of one dock at its face, along and across it, N/m (ours: 1e4, a
    /// magnet pair that opens by 0.13 mm at its 1.29 N limit). Only its ratio to
    /// `dock_bending_stiffness` splits the loads of a structure with loops.
    pub dock_axial_stiffness: f64,
    /// Bending stiffness of one dock, N·m/rad (ours: 0.42 = dock_axial_stiffness · ΔL²/4 for two
    /// magnets ΔL = 2τ/F = 13 mm apart, τ and F the paper's shear torque and tensile force).
    pub dock_bending_stiffness: f64,
    /// Speed below which the object's ground friction is regularized (linear), m/s (ours: 1 mm/s).
    pub object_speed_scale: f64,
}

impl Default for PhysicsSettings {
    fn default() -> Self {
        PhysicsSettings {
            module_mass: params::MODULE_MASS,
            max_payload_per_module: params::MODULE_MAX_PAYLOAD,
            module_diameter: params::MODULE_DIAMETER,
            dock_tensile_limit: params::MAGNET_TENSILE_FORCE,
            dock_shear_torque_limit: params::MAGNET_SHEAR_TORQUE,
            motor_rate: params::MOTOR_CONTROL_RATE,
            gravity: 9.81,
            wheel_friction: 0.8,
            traction_slip_speed: 0.005,
            traction_stiffness: 160.0,
            rolling_resistance: 0.01,
            rolling_speed_scale: 0.001,
            supply_voltage: 6.0,
            armature_resistance: 3.75,
            torque_constant: 1.68e-3,
            gear_ratio: 1000.0,
            gearbox_efficiency: 0.33,
            rotor_inertia: 1.0e-8,
            wheel_inertia: 8.0e-6,
            viscous_friction: 0.0165,
            speed_kp: 2.0,
            speed_ki: 40.0,
            contact_friction: 0.3,
            object_speed_scale: 0.001,
            payload_offset: [0.0, 0.0],
            com_height: 0.03,
            dock_axial_stiffness: 1.0e4,
            dock_bending_stiffness: 0.42,
        }
    }
}

/// How a field must compare with zero.
#[derive(Clone, Copy)]
enum Sign {
    Positive,
    NonNegative,
    Finite,
}

impl PhysicsSettings {
    /// The number of motor steps in a control period of `dt` s; `Err` says why unless `dt` is a
    /// whole number (≥ 1) of motor periods 1/`motor_rate` (to 1e-6 relative).
    pub fn motor_steps(&self, dt: f64) -> Result<usize, String> {
        let per = dt * self.motor_rate;
        let steps = per.round();
        if dt.is_finite() && steps >= 1.0 && (per - steps).abs() <= 1e-6 * steps {
            Ok(steps as usize)
        } else {
            Err(format!(
                "the control period {dt} s must be a whole number of motor periods of {} s",
                1.0 / self.motor_rate
            ))
        }
    }

    /// Checks every field (finite, and positive or non-negative as it must be); errors name the field.
    pub fn validate(&self) -> Result<(), PhysicsError> {
        use Sign::{Finite, NonNegative, Positive};
        let checks: [(&'static str, f64, Sign); 29] = [
            ("module_mass", self.module_mass, Positive),
            (
                "max_payload_per_module",
                self.max_payload_per_module,
                NonNegative,
            ),
            ("module_diameter", self.module_diameter, Positive),
            ("dock_tensile_limit", self.dock_tensile_limit, Positive),
            (
                "dock_shear_torque_limit",
                self.dock_shear_torque_limit,
                Positive,
            ),
            ("motor_rate", self.motor_rate, Positive),
            ("gravity", self.gravity, Positive),
            ("wheel_friction", self.wheel_friction, NonNegative),
            ("traction_slip_speed", self.traction_slip_speed, Positive),
            ("traction_stiffness", self.traction_stiffness, Positive),
            ("rolling_resistance", self.rolling_resistance, NonNegative),
            ("rolling_speed_scale", self.rolling_speed_scale, Positive),
            ("supply_voltage", self.supply_voltage, Positive),
            ("armature_resistance", self.armature_resistance, Positive),
            ("torque_constant", self.torque_constant, Positive),
            ("gear_ratio", self.gear_ratio, Positive),
            ("gearbox_efficiency", self.gearbox_efficiency, Positive),
            ("rotor_inertia", self.rotor_inertia, NonNegative),
            ("wheel_inertia", self.wheel_inertia, NonNegative),
            ("viscous_friction", self.viscous_friction, NonNegative),
            ("speed_kp", self.speed_kp, NonNegative),
            ("speed_ki", self.speed_ki, NonNegative),
            ("contact_friction", self.contact_friction, NonNegative),
            ("object_speed_scale", self.object_speed_scale, Positive),
            ("payload_offset", self.payload_offset[0], Finite),
            ("payload_offset", self.payload_offset[1], Finite),
            ("com_height", self.com_height, NonNegative),
            ("dock_axial_stiffness", self.dock_axial_stiffness, Positive),
            (
                "dock_bending_stiffness",
                self.dock_bending_stiffness,
                Positive,
            ),
        ];
        for (field, value, sign) in checks {
            let ok = value.is_finite()
                && match sign {
                    Positive => value > 0.0,
                    NonNegative => value >= 0.0,
                    Finite => true,
                };
            if !ok {
                let need = match sign {
                    Positive => "a finite number > 0",
                    NonNegative => "a finite number ≥ 0",
                    Finite => "a finite number",
                };
                return Err(PhysicsError::Setting {
                    field: field.to_string(),
                    message: format!("{value} must be {need}"),
                });
            }
        }
        if self.gearbox_efficiency > 1.0 {
            return Err(PhysicsError::Setting {
                field: "gearbox_efficiency".into(),
                message: format!("{} must be at most 1", self.gearbox_efficiency),
            });
        }
        if self.rotor_inertia * self.gear_ratio * self.gear_ratio + self.wheel_inertia <= 0.0 {
            return Err(PhysicsError::Setting {
                field: "wheel_inertia".into(),
                message: "rotor_inertia and wheel_inertia cannot both be 0".into(),
            });
        }
        Ok(())
    }

    /// Reads settings from a JSON file (missing fields take their defaults) and validates them.
    ///
    /// Errors name the file and the field: malformed JSON (with line and column), an unknown
    /// field, a wrong type, or a value out of range.
    pub fn from_json_file(path: &Path) -> Result<PhysicsSettings, PhysicsError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| PhysicsError::SettingsFile {
            file: file.clone(),
            field: ".".into(),
            message: format!("cannot read: {e}"),
        })?;
        Self::from_json_str(&text, &file)
    }

    /// Parses and validates settings JSON; `file` names the source in errors.
    pub fn from_json_str(text: &str, file: &str) -> Result<PhysicsSettings, PhysicsError> {
        let bad = |field: String, message: String| PhysicsError::SettingsFile {
            file: file.to_string(),
            field,
            message,
        };
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| bad(".".into(), syntax_message(&e)))?;
        if !value.is_object() {
            return Err(bad(".".into(), "expected a JSON object".into()));
        }
        let settings: PhysicsSettings = serde_path_to_error::deserialize(&value).map_err(|e| {
            let path = e.path().to_string();
            let message = e.into_inner().to_string();
            // An unknown field is reported at the parent path; name the field itself.
            let field = unknown_field_name(&message).unwrap_or(path);
            bad(field, message)
        })?;
        settings.validate().map_err(|e| match e {
            PhysicsError::Setting { field, message } => bad(field, message),
            other => other,
        })?;
        Ok(settings)
    }

    /// Mean wheel-ground normal force of a module carrying `payload_share` kg, N (the load of
    /// every wheel when the centre of mass is at the wheels' centroid and nothing accelerates).
    pub fn normal_force(&self, payload_share: f64) -> f64 {
        self.gravity * (self.module_mass + payload_share)
    }
}

/// A JSON syntax error with its position.
fn syntax_message(e: &serde_json::Error) -> String {
    format!(
        "malformed JSON at line {}, column {}: {e}",
        e.line(),
        e.column()
    )
}

/// The field named in serde's "unknown field `x`, expected ..." message.
fn unknown_field_name(message: &str) -> Option<String> {
    let rest = message.strip_prefix("unknown field `")?;
    let end = rest.find('`')?;
    Some(rest[..end].to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_validate_and_round_trip_through_json() {
        let s = PhysicsSettings::default();
        s.validate().unwrap();
        let text = serde_json::to_string(&s).unwrap();
        let back = PhysicsSettings::from_json_str(&text, "mem.json").unwrap();
        assert_eq!(back, s);
        let partial =
            PhysicsSettings::from_json_str(r#"{"wheel_friction": 0.5}"#, "p.json").unwrap();
        assert_eq!(partial.wheel_friction, 0.5);
        assert_eq!(partial.module_mass, 0.253);
    }

    #[test]
    fn unknown_field_is_rejected_naming_file_and_field() {
        let err =
            PhysicsSettings::from_json_str(r#"{"wheel_frition": 0.5}"#, "s.json").unwrap_err();
        let text = err.to_string();
        assert!(text.contains("s.json"), "{text}");
        assert!(text.contains("wheel_frition"), "{text}");
        match err {
            PhysicsError::SettingsFile { field, .. } => assert_eq!(field, "wheel_frition"),
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn out_of_range_values_name_their_field() {
        let err = PhysicsSettings::from_json_str(r#"{"gear_ratio": -3}"#, "g.json").unwrap_err();
        assert!(
            matches!(err, PhysicsError::SettingsFile { ref field, .. } if field == "gear_ratio")
        );
        let err = PhysicsSettings::from_json_str(r#"{"gravity": "x"}"#, "t.json").unwrap_err();
        assert!(matches!(err, PhysicsError::SettingsFile { ref field, .. } if field == "gravity"));
        let s = PhysicsSettings {
            gearbox_efficiency: 1.5,
            ..PhysicsSettings::default()
        };
        assert!(
            matches!(s.validate(), Err(PhysicsError::Setting { ref field, .. }) if field == "gearbox_efficiency")
        );
    }

    #[test]
    fn from_json_file_names_a_missing_file() {
        let err =
            PhysicsSettings::from_json_file(Path::new("/nonexistent/physics.json")).unwrap_err();
        assert!(err.to_string().contains("/nonexistent/physics.json"));
    }
}
