//! URDF for ROS 2, Gazebo, Isaac Sim, PyBullet and MuJoCo's URDF import.
//!
//! - `base_link`: the structure frame (origin on the floor under the structure origin; its inertial
//!   frame is its link frame, so a consumer's base pose is the structure pose). It carries
//!   [`BASE_LINK_MASS`], taken evenly from the module bodies so the total stays n·module_mass.
//! - Per module `ID` (fixed joint `ID_dock` at (x_i, y_i, 0)): a cylinder of the formation's
//!   diameter; `ID_wheel_link` on the `continuous` joint `ID_wheel`, whose origin turns the wheel
//!   frame by θ_i about z and whose axis is the frame's y (the axle a_i), so a positive joint speed
//!   rolls along +e_i; the joint's `<limit>` gives the stall torque and the no-load speed, its
//!   `<dynamics>` the axle's viscous friction.
//! - The free roll across e_i: 8 links `ID_roller_K` per wheel (the ball design of
//!   [`super::WheelDesign`], which fits PyBullet's 128 degrees of freedom up to 13 modules) on
//!   `continuous` joints `ID_roller_K_joint` about the rim's tangent, each a sphere that is the
//!   only collision geometry touching the floor. PyBullet reads their friction μ and a contact
//!   compliance ([`CONTACT_STIFFNESS`]) from its `<contact>` extension; PyBullet also puts a velocity motor on every joint by default, which
//!   must be switched off for the rollers (`setJointMotorControl2(..., VELOCITY_CONTROL, force=0)`).
//! - Casters: three frictionless collision balls per module link, 1 mm above the floor, that
//!   only catch a structure that tips ([`super::CASTERS`]; the module link's `<contact>` sets
//!   PyBullet's friction 0 for them, and the cylinder never touches the floor).
//! - `<ros2_control>`: one velocity command interface (and position and velocity states) per wheel
//!   joint, on `mock_components/GenericSystem`; swap the plugin for your hardware or simulator.

use std::f64::consts::FRAC_PI_2;

use super::mjcf::cylinder_inertia;
use super::xml::{num, nums, Xml};
use super::{
    caster_centers, roller_name, StructureModel, BASE_LINK_MASS, CASTER_RADIUS, MODULE_HEIGHT,
};

/// Vertical stiffness of a wheel's contact with the floor, N/m (ours: a 2.5 N wheel load sinks
/// 0.62 mm, more than the ball wheel's 0.38 mm ripple, and the wheel is built that much taller, see
/// [`super::Format::contact_sink`]). PyBullet's contacts are rigid by default, so of the wheels on
/// a plane three carry the whole weight and the rest spin unloaded; this compliance shares the
/// load among all wheels like equal springs under a rigid structure, as the dynamic model's
/// wheels are loaded. At a stiffer 2·10⁴ N/m (0.12 mm) the rollers' phase still set the loads and
/// the line of four, with no other wheel to hold it, drifted 5 mm along its line in a sideways
/// move.
pub const CONTACT_STIFFNESS: f64 = 4.0e3;

/// Contact damping, N·s/m: damping ratio 0.7 for one module's mass on [`CONTACT_STIFFNESS`].
fn contact_damping(model: &StructureModel) -> f64 {
    2.0 * 0.7 * (CONTACT_STIFFNESS * (model.body_mass + model.wheel.mass())).sqrt()
}

/// The URDF text of `model`.
pub fn render(model: &StructureModel) -> String {
    let mut x = Xml::new();
    x.comment(&model.title());
    x.comment("Conventions: the continuous joint ID_wheel drives module ID's omni-wheel; a positive joint speed rolls it along +e_i = (cos θ_i, sin θ_i) of the structure frame (base_link), as in Ω = M V. The roller joints ID_roller_K_joint are passive: in PyBullet switch off their default motors (VELOCITY_CONTROL, force=0).");
    x.open("robot", &[("name", model.name.clone())]);
    let zc = model.body_height;
    x.open("link", &[("name", "base_link".into())]);
    inertial(&mut x, [0.0; 3], BASE_LINK_MASS, [1e-6, 1e-6, 1e-6]);
    x.close("link");
    let body_mass = model.body_mass - BASE_LINK_MASS / model.modules.len() as f64;
    let radius = 0.5 * model.module_diameter;
    let (ir, iz) = cylinder_inertia(body_mass, radius, MODULE_HEIGHT);
    let w = &model.wheel;
    let ri = w.roller_inertia();
    for m in &model.modules {
        x.comment(&m.describe());
        x.open("link", &[("name", m.id.clone())]);
        inertial(&mut x, [0.0, 0.0, zc], body_mass, [ir, ir, iz]);
        for tag in ["visual", "collision"] {
            x.open(tag, &[]);
            origin(&mut x, [0.0, 0.0, zc], [0.0; 3]);
            x.open("geometry", &[]);
            x.empty(
                "cylinder",
                &[("radius", num(radius)), ("length", num(MODULE_HEIGHT))],
            );
            x.close("geometry");
            x.close(tag);
        }
        for (k, c) in caster_centers(model.module_diameter).iter().enumerate() {
            x.open("collision", &[("name", format!("{}_caster_{k}", m.id))]);
            origin(&mut x, *c, [0.0; 3]);
            x.open("geometry", &[]);
            x.empty("sphere", &[("radius", num(CASTER_RADIUS))]);
            x.close("geometry");
            x.close("collision");
        }
        x.open("contact", &[]);
        x.empty("lateral_friction", &[("value", "0".into())]);
        x.close("contact");
        x.close("link");
        joint(
            &mut x,
            &format!("{}_dock", m.id),
            "fixed",
            ("base_link", &m.id),
            [m.position[0], m.position[1], 0.0],
            [0.0; 3],
        );
        let wheel = format!("{}_wheel_link", m.id);
        x.open("link", &[("name", wheel.clone())]);
        inertial(
            &mut x,
            [0.0; 3],
            w.hub_mass,
            [
                w.hub_radial_inertia,
                w.hub_axial_inertia,
                w.hub_radial_inertia,
            ],
        );
        x.open("visual", &[]);
        origin(&mut x, [0.0; 3], [FRAC_PI_2, 0.0, 0.0]);
        x.open("geometry", &[]);
        x.empty(
            "cylinder",
            &[
                ("radius", num(w.roller_orbit)),
                ("length", num(w.roller_radius)),
            ],
        );
        x.close("geometry");
        x.close("visual");
        x.close("link");
        x.open(
            "joint",
            &[
                ("name", format!("{}_wheel", m.id)),
                ("type", "continuous".into()),
            ],
        );
        x.empty("parent", &[("link", m.id.clone())]);
        x.empty("child", &[("link", wheel.clone())]);
        origin(&mut x, [0.0, 0.0, w.radius], [0.0, 0.0, m.heading]);
        x.empty("axis", &[("xyz", "0 1 0".into())]);
        x.empty(
            "limit",
            &[
                ("effort", num(model.stall_torque)),
                (
                    "velocity",
                    num(model.motor.no_load_speed(model.supply_voltage)),
                ),
            ],
        );
        x.empty(
            "dynamics",
            &[
                ("damping", num(model.motor.viscous)),
                ("friction", "0".into()),
            ],
        );
        x.close("joint");
        for (k, ro) in w.rollers.iter().enumerate() {
            let name = roller_name(&m.id, k);
            x.open("link", &[("name", name.clone())]);
            inertial(&mut x, [0.0; 3], w.roller_mass, [ri, ri, ri]);
            for tag in ["visual", "collision"] {
                x.open(tag, &[]);
                x.open("geometry", &[]);
                x.empty("sphere", &[("radius", num(w.roller_radius))]);
                x.close("geometry");
                x.close(tag);
            }
            x.open("contact", &[]);
            x.empty("lateral_friction", &[("value", num(model.friction))]);
            x.empty("stiffness", &[("value", num(CONTACT_STIFFNESS))]);
            x.empty("damping", &[("value", num(contact_damping(model)))]);
            x.close("contact");
            x.close("link");
            x.open(
                "joint",
                &[
                    ("name", format!("{name}_joint")),
                    ("type", "continuous".into()),
                ],
            );
            x.empty("parent", &[("link", wheel.clone())]);
            x.empty("child", &[("link", name)]);
            origin(&mut x, ro.center, [0.0; 3]);
            x.empty("axis", &[("xyz", nums(&ro.axis))]);
            x.close("joint");
        }
    }
    ros2_control(&mut x, model);
    x.close("robot");
    x.finish()
}

/// `<origin xyz rpy>`.
fn origin(x: &mut Xml, xyz: [f64; 3], rpy: [f64; 3]) {
    x.empty("origin", &[("xyz", nums(&xyz)), ("rpy", nums(&rpy))]);
}

/// `<inertial>` with a diagonal inertia about the centre of mass at `com`.
fn inertial(x: &mut Xml, com: [f64; 3], mass: f64, diag: [f64; 3]) {
    x.open("inertial", &[]);
    origin(x, com, [0.0; 3]);
    x.empty("mass", &[("value", num(mass))]);
    x.empty(
        "inertia",
        &[
            ("ixx", num(diag[0])),
            ("ixy", "0".into()),
            ("ixz", "0".into()),
            ("iyy", num(diag[1])),
            ("iyz", "0".into()),
            ("izz", num(diag[2])),
        ],
    );
    x.close("inertial");
}

/// A joint with only parent, child and origin (fixed joints).
fn joint(
    x: &mut Xml,
    name: &str,
    kind: &str,
    (parent, child): (&str, &str),
    xyz: [f64; 3],
    rpy: [f64; 3],
) {
    x.open(
        "joint",
        &[("name", name.to_string()), ("type", kind.to_string())],
    );
    x.empty("parent", &[("link", parent.to_string())]);
    x.empty("child", &[("link", child.to_string())]);
    origin(x, xyz, rpy);
    x.close("joint");
}

/// The `<ros2_control>` block: a velocity command interface per wheel joint.
fn ros2_control(x: &mut Xml, model: &StructureModel) {
    x.open(
        "ros2_control",
        &[("name", model.name.clone()), ("type", "system".into())],
    );
    x.open("hardware", &[]);
    x.element("plugin", "mock_components/GenericSystem");
    x.close("hardware");
    for m in &model.modules {
        x.open("joint", &[("name", format!("{}_wheel", m.id))]);
        x.empty("command_interface", &[("name", "velocity".into())]);
        x.empty("state_interface", &[("name", "position".into())]);
        x.empty("state_interface", &[("name", "velocity".into())]);
        x.close("joint");
    }
    x.close("ros2_control");
}
