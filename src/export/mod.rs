//! Export of a structure with its wheel headings to the files simulators load: MJCF (MuJoCo) and
//! URDF (ROS 2, Gazebo, Isaac Sim, PyBullet, MuJoCo's URDF import).
//!
//! Both formats describe the same [`StructureModel`], built once from a formation with a heading
//! for every module and the dynamic model's [`PhysicsSettings`] (masses, friction, wheel and
//! motor constants), so a structure exported here is the one `simulate --model dynamic` runs:
//!
//! - **Chassis:** the structure origin (the centroid, or the file's `origin`) is the chassis frame,
//!   x along the formation's x, z up, z = 0 on the floor. MJCF gives it a free joint; in URDF it is
//!   `base_link`.
//! - **Modules:** one body per module, rigidly attached at (x_i, y_i): a cylinder of the
//!   formation's `module_diameter` that carries the module's mass less its wheel's.
//! - **Wheels:** per module one omni-wheel of the formation's `wheel_radius` R, its axle along
//!   a_i = (−sin θ_i, cos θ_i, 0) at height R, driven by the joint `ID_wheel` (also the actuator's
//!   name). A positive joint speed ω rolls the wheel along +e_i = (cos θ_i, sin θ_i) at ωR, as in
//!   Ω = M V. The wheel's free roll across e_i comes from explicit passive rollers on its rim
//!   (see [`wheel`]): hinge joints that every consumer simulates, unlike Gazebo-only friction
//!   directions, and that stay correct over any number of revolutions, unlike a sphere on two
//!   stacked hinges whose roller axis tumbles with the drive angle.
//!
//! SI units throughout. Module ids and headings are kept in names and comments (and, in MJCF, as
//! `<custom>` numerics `ID_heading`), so the file reads back.

pub mod mjcf;
pub mod urdf;
pub mod wheel;
mod xml;

use crate::formation::Formation;
use crate::kinematics;
use crate::math;
use crate::physics::motor::MotorModel;
use crate::physics::PhysicsSettings;

pub use wheel::{WheelDesign, WheelModel};

/// A file format omniform writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// MuJoCo's MJCF: a scene with a floor and the structure on a free joint.
    Mjcf,
    /// URDF: `base_link`, module and wheel links, roller joints and a `ros2_control` block.
    Urdf,
}

impl Format {
    /// The wheel design this format's consumers can simulate (see [`WheelDesign`]).
    pub fn wheel_design(self) -> WheelDesign {
        match self {
            Format::Mjcf => WheelDesign::Rim,
            Format::Urdf => WheelDesign::Ball,
        }
    }

    /// How far the format's floor contact sinks a wheel under its share of `settings`' weight, m
    /// (the wheel is built that much taller): URDF's compliant PyBullet contact
    /// ([`urdf::CONTACT_STIFFNESS`]); MJCF's stiff contacts sink a wheel 0.05 mm, left as it is.
    pub fn contact_sink(self, settings: &PhysicsSettings) -> f64 {
        match self {
            Format::Mjcf => 0.0,
            Format::Urdf => settings.gravity * settings.module_mass / urdf::CONTACT_STIFFNESS,
        }
    }

    /// Parses `mjcf` or `urdf`.
    pub fn parse(text: &str) -> Result<Format, ExportError> {
        match text {
            "mjcf" => Ok(Format::Mjcf),
            "urdf" => Ok(Format::Urdf),
            other => Err(ExportError::Format(other.to_string())),
        }
    }

    /// The format a file name implies: `.urdf` → URDF, `.xml`/`.mjcf` → MJCF.
    pub fn from_extension(path: &std::path::Path) -> Option<Format> {
        match path.extension()?.to_str()? {
            "urdf" => Some(Format::Urdf),
            "xml" | "mjcf" => Some(Format::Mjcf),
            _ => None,
        }
    }

    /// The lower-case name (`mjcf`, `urdf`).
    pub fn name(self) -> &'static str {
        match self {
            Format::Mjcf => "mjcf",
            Format::Urdf => "urdf",
        }
    }
}

/// What drives each wheel joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Actuator {
    /// A velocity servo: the command is the wheel speed, rad/s; its torque is limited to the
    /// motor's stall torque at the wheel.
    #[default]
    Velocity,
    /// The DC gear motor itself: the command is the armature voltage, V (limited to the supply);
    /// back-EMF and axle friction are the joint's damping, the reflected rotor its armature.
    Motor,
}

impl Actuator {
    /// Parses `velocity` or `motor`.
    pub fn parse(text: &str) -> Result<Actuator, ExportError> {
        match text {
            "velocity" => Ok(Actuator::Velocity),
            "motor" => Ok(Actuator::Motor),
            other => Err(ExportError::Actuator(other.to_string())),
        }
    }

    /// The lower-case name (`velocity`, `motor`).
    pub fn name(self) -> &'static str {
        match self {
            Actuator::Velocity => "velocity",
            Actuator::Motor => "motor",
        }
    }
}

/// Why a structure could not be exported.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ExportError {
    /// Some module has no heading.
    #[error("field `modules[{index}].heading`: module {id} has no heading: export needs a heading for every module (a result file of `optimize`, or a formation whose modules all have `heading`)")]
    MissingHeading {
        /// Index of the first module without one (file order).
        index: usize,
        /// Its id.
        id: String,
    },
    /// An unknown format name.
    #[error("unknown export format \"{0}\" (known: mjcf, urdf)")]
    Format(String),
    /// An unknown actuator name.
    #[error("unknown actuator \"{0}\" (known: velocity, motor)")]
    Actuator(String),
    /// Two generated names coincide (module ids that collide once suffixed).
    #[error("module ids {first:?} and {second:?} give the same name \"{name}\" in the exported file: rename one")]
    NameClash {
        /// The clashing name.
        name: String,
        /// The id of the first module that produced it.
        first: String,
        /// The id of the second.
        second: String,
    },
    /// The settings give a wheel that cannot be built (its mass budget exceeds the module's).
    #[error("physics settings: {0}")]
    Settings(String),
}

/// Anti-tip casters per module: frictionless balls under the module body that hang
/// [`CASTER_CLEARANCE`] above the floor, so the wheels carry the weight (as in the dynamic
/// model) and the balls only catch a structure that tips, like the support balls of a
/// single-wheeled robot. A line of modules has all its wheels on one line and would fall over
/// without them.
pub const CASTERS: usize = 3;
/// Radius of a caster ball, m.
pub const CASTER_RADIUS: f64 = 0.005;
/// Gap between a caster ball and the floor while the structure stands level, m.
pub const CASTER_CLEARANCE: f64 = 0.0005;
/// Distance of the casters from the module centre, as a share of the module diameter.
pub const CASTER_REACH: f64 = 0.35;

/// Centres of a module's caster balls relative to the module centre on the floor, m: on a
/// circle of [`CASTER_REACH`]·d at 90°, 210° and 330°, [`CASTER_CLEARANCE`] + radius up.
pub fn caster_centers(module_diameter: f64) -> Vec<[f64; 3]> {
    (0..CASTERS)
        .map(|k| {
            let a = std::f64::consts::FRAC_PI_2
                + 2.0 * std::f64::consts::PI * k as f64 / CASTERS as f64;
            let r = CASTER_REACH * module_diameter;
            [
                r * math::cos(a),
                r * math::sin(a),
                CASTER_CLEARANCE + CASTER_RADIUS,
            ]
        })
        .collect()
}

/// Height of a module's body, m (ours: the paper's modules are about 5 cm tall).
pub const MODULE_HEIGHT: f64 = 0.04;

/// Mass of `base_link` in URDF, kg: a frame needs an inertia in several consumers; this mass is
/// taken from the modules so the total stays n·module_mass.
pub const BASE_LINK_MASS: f64 = 1.0e-3;

/// Physics-step period written into the MJCF scene, s (half the 500 Hz motor period by default).
pub fn timestep(settings: &PhysicsSettings) -> f64 {
    0.5 / settings.motor_rate
}

/// One module as exported.
#[derive(Debug, Clone, PartialEq)]
pub struct ExportModule {
    /// The module's id (names: `ID`, `ID_wheel`, `ID_roller_K`).
    pub id: String,
    /// Centre in the chassis (structure) frame, m.
    pub position: [f64; 2],
    /// Wheel heading θ_i in the structure frame, rad.
    pub heading: f64,
}

impl ExportModule {
    /// Drive direction e_i = (cos θ_i, sin θ_i).
    pub fn drive(&self) -> [f64; 2] {
        [math::cos(self.heading), math::sin(self.heading)]
    }

    /// The comment that names the module, its centre and heading (rad, and degrees labelled).
    pub fn describe(&self) -> String {
        format!(
            "module {}: centre ({}, {}) m in the structure frame, wheel heading θ = {} rad ({:.6} deg)",
            self.id,
            xml::num(self.position[0]),
            xml::num(self.position[1]),
            xml::num(self.heading),
            self.heading.to_degrees()
        )
    }

    /// Axle direction a_i = (−sin θ_i, cos θ_i): a positive rotation about it rolls along +e_i.
    pub fn axle(&self) -> [f64; 2] {
        [-math::sin(self.heading), math::cos(self.heading)]
    }
}

/// Everything both writers need: the modules, the wheel, masses and the drive constants.
#[derive(Debug, Clone, PartialEq)]
pub struct StructureModel {
    /// Formation name.
    pub name: String,
    /// The modules in file order.
    pub modules: Vec<ExportModule>,
    /// Docked centre distance d, m (the module cylinder's diameter).
    pub module_diameter: f64,
    /// The omni-wheel (radius, rollers, masses).
    pub wheel: WheelModel,
    /// Mass of one module's body without its wheel, kg.
    pub body_mass: f64,
    /// Height of the module body's centre of mass (and of its cylinder's centre) above the
    /// floor, m: placed so that body and wheel together have their centre of mass at the
    /// settings' `com_height`, the height the dynamic model's load transfer uses.
    pub body_height: f64,
    /// Wheel–floor friction μ.
    pub friction: f64,
    /// Rolling-resistance coefficient of the rollers across the drive direction, 1.
    pub rolling_resistance: f64,
    /// Gravitational acceleration, m/s².
    pub gravity: f64,
    /// The DC gear motor of every wheel.
    pub motor: MotorModel,
    /// Rotor inertia reflected to the wheel, G²·J_rotor, kg·m² (a joint's armature).
    pub reflected_rotor_inertia: f64,
    /// Stall torque at the wheel, η·G·k_t·U/R_a, N·m (the velocity servo's torque limit).
    pub stall_torque: f64,
    /// Velocity-servo gain, N·m per rad/s.
    pub servo_gain: f64,
    /// Motor supply voltage, V.
    pub supply_voltage: f64,
    /// The actuator kind.
    pub actuator: Actuator,
    /// The format this model is for.
    pub format: Format,
    /// Physics-step period, s.
    pub timestep: f64,
    /// The wheel matrix M (n × 3, row i = (1/R)[cos θ_i, sin θ_i, r_ix sin θ_i − r_iy cos θ_i]).
    pub matrix: Vec<[f64; 3]>,
}

impl StructureModel {
    /// Builds the model of `formation` (every module must have a heading) under `settings`, with
    /// the wheel design of `format`.
    pub fn new(
        formation: &Formation,
        settings: &PhysicsSettings,
        actuator: Actuator,
        format: Format,
    ) -> Result<StructureModel, ExportError> {
        let positions = formation.positions();
        let mut modules = Vec::with_capacity(formation.len());
        for (index, (m, p)) in formation.modules.iter().zip(&positions).enumerate() {
            let heading = m.heading.ok_or_else(|| ExportError::MissingHeading {
                index,
                id: m.id.clone(),
            })?;
            modules.push(ExportModule {
                id: m.id.clone(),
                position: *p,
                heading,
            });
        }
        check_names(&modules)?;
        let wheel = WheelModel::new(
            format.wheel_design(),
            formation.wheel_radius,
            settings.wheel_inertia,
            settings.module_mass,
            format.contact_sink(settings),
        )
        .map_err(ExportError::Settings)?;
        let body_mass = settings.module_mass - wheel.mass();
        let body_height = (settings.com_height * settings.module_mass
            - wheel.mass() * formation.wheel_radius)
            / body_mass;
        if body_height - 0.5 * MODULE_HEIGHT < 2.0 * CASTER_CLEARANCE {
            return Err(ExportError::Settings(format!(
                "com_height {} m puts the {} m tall module body into the floor (the centre of mass must be at least {:.4} m up)",
                settings.com_height,
                MODULE_HEIGHT,
                (body_mass * (0.5 * MODULE_HEIGHT + 2.0 * CASTER_CLEARANCE)
                    + wheel.mass() * formation.wheel_radius)
                    / settings.module_mass
            )));
        }
        let motor = MotorModel::from_settings(settings);
        let matrix = modules
            .iter()
            .map(|m| kinematics::row(m.position, m.heading, formation.wheel_radius))
            .collect();
        let reflected = settings.rotor_inertia * settings.gear_ratio * settings.gear_ratio;
        let stall_torque = motor.torque_per_volt() * settings.supply_voltage;
        Ok(StructureModel {
            name: formation.name.clone(),
            modules,
            module_diameter: formation.module_diameter,
            body_mass,
            body_height,
            wheel,
            friction: settings.wheel_friction,
            rolling_resistance: settings.rolling_resistance,
            gravity: settings.gravity,
            motor,
            reflected_rotor_inertia: reflected,
            stall_torque,
            servo_gain: servo_gain(reflected + settings.wheel_inertia, timestep(settings)),
            supply_voltage: settings.supply_voltage,
            actuator,
            format,
            timestep: timestep(settings),
            matrix,
        })
    }

    /// The file's first comment: tool, format, formation, size and mass.
    pub fn title(&self) -> String {
        format!(
            "omniform {} export ({}): formation \"{}\", {} modules, total mass {} kg. SI units.",
            env!("CARGO_PKG_VERSION"),
            self.format.name().to_uppercase(),
            self.name,
            self.modules.len(),
            xml::num(self.total_mass())
        )
    }

    /// Total mass of the structure, kg (n·module_mass).
    pub fn total_mass(&self) -> f64 {
        self.modules.len() as f64 * (self.body_mass + self.wheel.mass())
    }

    /// Weight one wheel carries when the structure stands still with its weight shared evenly, N.
    pub fn wheel_load(&self) -> f64 {
        self.gravity * (self.body_mass + self.wheel.mass())
    }
}

/// The servo gain kv for a wheel of inertia `inertia` (kg·m²) stepped at `h` s: time constant
/// J/kv of 4 steps, fast next to the 10 ms control period and stable under implicit integration.
fn servo_gain(inertia: f64, h: f64) -> f64 {
    inertia / (4.0 * h)
}

/// Every name a module produces, so no two modules produce the same one.
fn check_names(modules: &[ExportModule]) -> Result<(), ExportError> {
    let mut seen: std::collections::HashMap<String, &str> = std::collections::HashMap::new();
    for m in modules {
        for name in names_of(&m.id) {
            if let Some(first) = seen.insert(name.clone(), &m.id) {
                return Err(ExportError::NameClash {
                    name,
                    first: first.to_string(),
                    second: m.id.clone(),
                });
            }
        }
    }
    Ok(())
}

/// The names a module with `id` gives its parts (see [`WheelModel::ROLLERS`]).
fn names_of(id: &str) -> Vec<String> {
    let mut v = vec![
        id.to_string(),
        format!("{id}_wheel"),
        format!("{id}_wheel_link"),
        format!("{id}_suspension"),
        format!("{id}_dock"),
        format!("{id}_heading"),
        format!("{id}_wheel_speed"),
    ];
    v.extend((0..WheelModel::ROLLERS).map(|k| roller_name(id, k)));
    v.extend((0..CASTERS).map(|k| format!("{id}_caster_{k}")));
    v
}

/// Name of roller `k` of module `id` (its body or link, and `_joint` for its hinge).
pub(crate) fn roller_name(id: &str, k: usize) -> String {
    format!("{id}_roller_{k}")
}

/// Renders `model` in its format.
pub fn render(model: &StructureModel) -> String {
    match model.format {
        Format::Mjcf => mjcf::render(model),
        Format::Urdf => urdf::render(model),
    }
}

/// Exports `formation` in `format` under `settings` with `actuator`: the file's text.
pub fn export(
    formation: &Formation,
    format: Format,
    settings: &PhysicsSettings,
    actuator: Actuator,
) -> Result<String, ExportError> {
    let model = StructureModel::new(formation, settings, actuator, format)?;
    Ok(render(&model))
}

#[cfg(test)]
mod tests;
