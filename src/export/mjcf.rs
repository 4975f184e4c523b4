//! MJCF for MuJoCo: a scene with a floor and the structure on a free joint.
//!
//! - `<option>`: timestep [`super::timestep`] (two physics steps per 500 Hz motor period), the
//!   settings' gravity, implicit-fast integration (stable under the velocity servo's gain and the
//!   motor's back-EMF damping) and elliptic friction cones (Coulomb's circle, not a pyramid).
//! - Collision filter: rollers (contype 2) touch only the floor, module cylinders (contype 4) the
//!   floor and anything a user adds with MuJoCo's default contype 1, never each other or their
//!   own wheel; the floor accepts all three (conaffinity 7).
//! - Contacts are stiff (solref 4 ms, twice the timestep pair) so a wheel sinks by a fraction of a
//!   millimetre instead of the default's millimetres, which would shrink the rolling radius.
//! - Wheel joint `ID_wheel`: hinge about the wheel frame's y (the axle a_i), with the rotor's
//!   inertia reflected through the gearbox as its `armature`. Actuator `ID_wheel`: a `velocity`
//!   servo (command: wheel speed, rad/s; torque limited to the stall torque) or, with
//!   [`Actuator::Motor`], a `motor` whose command is the armature voltage (V, limited to the
//!   supply): torque = (η G k_t / R_a)·U, with the back-EMF η G² k_t k_e / R_a plus the axle's
//!   viscous friction as the joint's damping — the DC motor of the dynamic model, exactly.
//! - Casters `ID_caster_K`: frictionless (condim 1, priority over the floor) balls 1 mm above
//!   the floor that only catch a structure that tips ([`super::CASTERS`]).
//! - Roller joints `ID_roller_K_joint`: passive hinges whose `frictionloss` is the rolling
//!   resistance c_rr·N·r of a roller carrying the wheel's static load N. MuJoCo's dry friction is
//!   a soft constraint whose regularizer grows with the joint's inverse inertia: with the default
//!   `solimpfriction` a roller of 3·10⁻⁹ kg·m² delivered a tenth of that torque (and the floor
//!   contacts crept sideways instead), so the rollers' friction constraints are made nearly hard
//!   ([`FRICTION_IMPEDANCE`], time constant two timesteps).
//! - Suspension `ID_suspension`: a vertical slide joint between module and wheel, a spring that
//!   sinks [`SUSPENSION_DEFLECTION`] under the wheel's share of the weight (preloaded so the
//!   structure stands at its nominal height) with a light damper ([`SUSPENSION_DAMPING_RATIO`]).
//!   These are the dynamic model's equal vertical springs under a rigid structure. Without them
//!   the stiff floor contacts (a wheel sinks 0.05 mm) shared the weight by the rollers' phase
//!   (the ride ripples by 0.19 mm): on the 2×3 rectangle two wheels carried 6.7 N and four 0.4 N.
//! - Sensors `ID_wheel_speed`: the wheel joints' velocities, rad/s. `<custom>` numerics
//!   `ID_heading` hold θ_i (rad) and `ID_position` hold (x_i, y_i) (m), so scripts read them back.

use super::xml::{num, nums, Xml};
use super::{caster_centers, roller_name, Actuator, StructureModel, CASTER_RADIUS, MODULE_HEIGHT};

/// Contact time constant of the wheels on the floor, s.
const CONTACT_TIMECONST: f64 = 0.004;

/// Impedance (MuJoCo's `solimpfriction` d) of the rollers' dry-friction constraints, 1: close to
/// 1, so the regularizer (1 − d)/d times the roller's inverse inertia leaves the friction hard.
pub const FRICTION_IMPEDANCE: f64 = 0.9999;

/// Static sinking of a wheel's suspension spring under its share of the weight, m: ten times the
/// roller ripple, so a roller's phase moves the wheel's load by about ±5 %.
pub const SUSPENSION_DEFLECTION: f64 = 0.002;

/// Damping ratio of a module bouncing on its suspension spring, 1: light, so the damper takes
/// little of the ripple's energy.
pub const SUSPENSION_DAMPING_RATIO: f64 = 0.2;

/// The MJCF text of `model`.
pub fn render(model: &StructureModel) -> String {
    let mut x = Xml::new();
    header(&mut x, model);
    x.open("mujoco", &[("model", model.name.clone())]);
    x.empty(
        "compiler",
        &[("angle", "radian".into()), ("autolimits", "true".into())],
    );
    x.empty(
        "option",
        &[
            ("timestep", num(model.timestep)),
            ("gravity", nums(&[0.0, 0.0, -model.gravity])),
            ("integrator", "implicitfast".into()),
            ("cone", "elliptic".into()),
        ],
    );
    custom(&mut x, model);
    x.open("worldbody", &[]);
    x.empty(
        "light",
        &[
            ("pos", "0 0 3".into()),
            ("dir", "0 0 -1".into()),
            ("directional", "true".into()),
        ],
    );
    x.empty(
        "geom",
        &[
            ("name", "floor".into()),
            ("type", "plane".into()),
            ("size", "0 0 0.05".into()),
            ("friction", friction(model.friction)),
            ("solref", solref()),
            ("contype", "1".into()),
            ("conaffinity", "7".into()),
            ("rgba", "0.85 0.85 0.85 1".into()),
        ],
    );
    x.comment("The structure: its frame is the structure origin (the centroid unless the file gives one) on the floor, x along the formation's x.");
    x.open(
        "body",
        &[("name", "chassis".into()), ("pos", "0 0 0".into())],
    );
    x.empty("freejoint", &[("name", "chassis".into())]);
    x.empty(
        "site",
        &[("name", "chassis".into()), ("size", "0.005".into())],
    );
    for m in 0..model.modules.len() {
        module(&mut x, model, m);
    }
    x.close("body");
    x.close("worldbody");
    actuators(&mut x, model);
    x.open("sensor", &[]);
    for m in &model.modules {
        x.empty(
            "jointvel",
            &[
                ("name", format!("{}_wheel_speed", m.id)),
                ("joint", format!("{}_wheel", m.id)),
            ],
        );
    }
    x.close("sensor");
    x.close("mujoco");
    x.finish()
}

/// The file's opening comments: what it is and the conventions scripts rely on.
fn header(x: &mut Xml, model: &StructureModel) {
    x.comment(&model.title());
    x.comment("Conventions: joint and actuator ID_wheel drive module ID's omni-wheel; a positive command or joint speed rolls it along +e_i = (cos θ_i, sin θ_i) of the structure frame, as in Ω = M V. Sensors ID_wheel_speed read the wheel speeds (rad/s); custom numerics ID_heading and ID_position hold θ_i (rad) and (x_i, y_i) (m).");
    let what = match model.actuator {
        Actuator::Velocity => format!(
            "Actuators: velocity servos, command = wheel speed (rad/s), torque limited to ±{} N·m.",
            num(model.stall_torque)
        ),
        Actuator::Motor => format!(
            "Actuators: DC gear motors, command = armature voltage (V, ±{}); torque = {} N·m/V · U minus the joint damping {} N·m·s/rad (back-EMF and axle friction).",
            num(model.supply_voltage),
            num(model.motor.torque_per_volt()),
            num(model.motor.damping())
        ),
    };
    x.comment(&what);
    x.comment("Omni-wheels: 24 passive spherical rollers on each rim (explicit roller joints), so the wheel rolls freely across its drive direction over any number of revolutions.");
}

/// The `<custom>` numerics that carry the module ids, positions and headings.
fn custom(x: &mut Xml, model: &StructureModel) {
    x.open("custom", &[]);
    x.empty(
        "text",
        &[
            ("name", "omniform_formation".into()),
            ("data", model.name.clone()),
        ],
    );
    for m in &model.modules {
        x.empty(
            "numeric",
            &[
                ("name", format!("{}_heading", m.id)),
                ("data", num(m.heading)),
            ],
        );
        x.empty(
            "numeric",
            &[
                ("name", format!("{}_position", m.id)),
                ("data", nums(&m.position)),
            ],
        );
    }
    x.close("custom");
}

/// MuJoCo's friction triple: sliding μ, torsional and rolling (the last two unused at condim 3).
fn friction(mu: f64) -> String {
    nums(&[mu, 0.005, 0.0001])
}

fn solref() -> String {
    nums(&[CONTACT_TIMECONST, 1.0])
}

/// Module `i`'s body, its wheel and the wheel's rollers.
fn module(x: &mut Xml, model: &StructureModel, i: usize) {
    let m = &model.modules[i];
    let w = &model.wheel;
    x.comment(&m.describe());
    x.open(
        "body",
        &[
            ("name", m.id.clone()),
            ("pos", nums(&[m.position[0], m.position[1], 0.0])),
        ],
    );
    let radius = 0.5 * model.module_diameter;
    let zc = model.body_height;
    let (ir, iz) = cylinder_inertia(model.body_mass, radius, MODULE_HEIGHT);
    x.empty(
        "inertial",
        &[
            ("pos", nums(&[0.0, 0.0, zc])),
            ("mass", num(model.body_mass)),
            ("diaginertia", nums(&[ir, ir, iz])),
        ],
    );
    x.empty(
        "geom",
        &[
            ("name", m.id.clone()),
            ("type", "cylinder".into()),
            ("size", nums(&[radius, 0.5 * MODULE_HEIGHT])),
            ("pos", nums(&[0.0, 0.0, zc])),
            ("contype", "4".into()),
            ("conaffinity", "1".into()),
            ("rgba", "0.3 0.5 0.8 0.6".into()),
        ],
    );
    for (k, c) in caster_centers(model.module_diameter).iter().enumerate() {
        x.empty(
            "geom",
            &[
                ("name", format!("{}_caster_{k}", m.id)),
                ("type", "sphere".into()),
                ("size", num(CASTER_RADIUS)),
                ("pos", nums(c)),
                ("condim", "1".into()),
                ("priority", "1".into()),
                ("contype", "2".into()),
                ("conaffinity", "0".into()),
                ("mass", "0".into()),
                ("rgba", "0.6 0.6 0.6 1".into()),
            ],
        );
    }
    x.open(
        "body",
        &[
            ("name", format!("{}_wheel_link", m.id)),
            ("pos", nums(&[0.0, 0.0, w.radius])),
            ("axisangle", nums(&[0.0, 0.0, 1.0, m.heading])),
        ],
    );
    let damping = match model.actuator {
        Actuator::Velocity => 0.0,
        Actuator::Motor => model.motor.damping(),
    };
    let (stiffness, preload, suspension_damping) = suspension(model);
    x.empty(
        "joint",
        &[
            ("name", format!("{}_suspension", m.id)),
            ("type", "slide".into()),
            ("axis", "0 0 1".into()),
            ("stiffness", num(stiffness)),
            ("springref", num(preload)),
            ("damping", num(suspension_damping)),
        ],
    );
    x.empty(
        "joint",
        &[
            ("name", format!("{}_wheel", m.id)),
            ("type", "hinge".into()),
            ("axis", "0 1 0".into()),
            ("damping", num(damping)),
            ("armature", num(model.reflected_rotor_inertia)),
        ],
    );
    x.empty(
        "inertial",
        &[
            ("pos", "0 0 0".into()),
            ("mass", num(w.hub_mass)),
            (
                "diaginertia",
                nums(&[
                    w.hub_radial_inertia,
                    w.hub_axial_inertia,
                    w.hub_radial_inertia,
                ]),
            ),
        ],
    );
    x.empty(
        "geom",
        &[
            ("type", "cylinder".into()),
            ("size", nums(&[w.roller_orbit, 0.5 * w.roller_radius])),
            ("zaxis", "0 1 0".into()),
            ("contype", "0".into()),
            ("conaffinity", "0".into()),
            ("rgba", "0.2 0.2 0.2 1".into()),
        ],
    );
    let frictionloss = rolling_frictionloss(model);
    let ri = w.roller_inertia();
    for (k, ro) in w.rollers.iter().enumerate() {
        let name = roller_name(&m.id, k);
        x.open(
            "body",
            &[
                ("name", name.clone()),
                ("pos", nums(&ro.center)),
                ("zaxis", nums(&ro.axis)),
            ],
        );
        x.empty(
            "joint",
            &[
                ("name", format!("{name}_joint")),
                ("type", "hinge".into()),
                ("axis", "0 0 1".into()),
                ("frictionloss", num(frictionloss)),
                ("solreffriction", nums(&[2.0 * model.timestep, 1.0])),
                (
                    "solimpfriction",
                    nums(&[FRICTION_IMPEDANCE, FRICTION_IMPEDANCE, 0.001]),
                ),
            ],
        );
        x.empty(
            "inertial",
            &[
                ("pos", "0 0 0".into()),
                ("mass", num(w.roller_mass)),
                ("diaginertia", nums(&[ri, ri, ri])),
            ],
        );
        x.empty(
            "geom",
            &[
                ("type", "sphere".into()),
                ("size", num(w.roller_radius)),
                ("friction", friction(model.friction)),
                ("solref", solref()),
                ("condim", "3".into()),
                ("contype", "2".into()),
                ("conaffinity", "0".into()),
                ("rgba", "0.1 0.1 0.1 1".into()),
            ],
        );
        x.close("body");
    }
    x.close("body");
    x.close("body");
}

/// One actuator per wheel, named like its joint.
fn actuators(x: &mut Xml, model: &StructureModel) {
    x.open("actuator", &[]);
    for m in &model.modules {
        let name = format!("{}_wheel", m.id);
        match model.actuator {
            Actuator::Velocity => x.empty(
                "velocity",
                &[
                    ("name", name.clone()),
                    ("joint", name),
                    ("kv", num(model.servo_gain)),
                    (
                        "forcerange",
                        nums(&[-model.stall_torque, model.stall_torque]),
                    ),
                ],
            ),
            Actuator::Motor => x.empty(
                "motor",
                &[
                    ("name", name.clone()),
                    ("joint", name),
                    ("gear", num(model.motor.torque_per_volt())),
                    (
                        "ctrlrange",
                        nums(&[-model.supply_voltage, model.supply_voltage]),
                    ),
                ],
            ),
        }
    }
    x.close("actuator");
}

/// (about a diameter, about the axis) of a solid cylinder of `mass` kg, `radius` and `height` m.
pub(crate) fn cylinder_inertia(mass: f64, radius: f64, height: f64) -> (f64, f64) {
    (
        mass * (3.0 * radius * radius + height * height) / 12.0,
        0.5 * mass * radius * radius,
    )
}

/// A wheel's suspension: spring stiffness (N/m), its rest position (m, below the nominal one by
/// the static deflection, so the static load holds the wheel at its nominal height) and the
/// damping (N·s/m) for [`SUSPENSION_DAMPING_RATIO`] with the module's mass on the spring.
pub(crate) fn suspension(model: &StructureModel) -> (f64, f64, f64) {
    let load = model.wheel_load();
    let stiffness = load / SUSPENSION_DEFLECTION;
    let mass = load / model.gravity;
    let damping = 2.0 * SUSPENSION_DAMPING_RATIO * (stiffness * mass).sqrt();
    (stiffness, -SUSPENSION_DEFLECTION, damping)
}

/// A roller's axle friction torque, N·m: rolling resistance c_rr·N at its contact radius r.
pub(crate) fn rolling_frictionloss(model: &StructureModel) -> f64 {
    model.rolling_resistance * model.wheel_load() * model.wheel.roller_radius
}
