//! Tests of the structure model and of both writers' structure (the consumers' own checks are in
//! tests/export.rs and tests/python/test_export.py).

use super::*;
use crate::formation::Formation;
use roxmltree::{Document, Node};

/// The 2×3 rectangle (0.1 m pitch) with distinct headings.
fn rectangle() -> Formation {
    let centers = [
        [0.0, 0.0],
        [0.1, 0.0],
        [0.2, 0.0],
        [0.0, 0.1],
        [0.1, 0.1],
        [0.2, 0.1],
    ];
    let mut f = Formation::from_centers("rect", &centers).unwrap();
    for (i, m) in f.modules.iter_mut().enumerate() {
        m.id = format!("m{i}");
    }
    f.with_headings(&[0.0, 0.4, 1.3, 2.0, 2.9, 3.1])
}

fn model(actuator: Actuator, format: Format) -> StructureModel {
    StructureModel::new(&rectangle(), &PhysicsSettings::default(), actuator, format).unwrap()
}

fn elements<'a>(doc: &'a Document, tag: &str) -> Vec<Node<'a, 'a>> {
    doc.descendants().filter(|n| n.has_tag_name(tag)).collect()
}

fn parse3(text: &str) -> [f64; 3] {
    let v: Vec<f64> = text
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect();
    [v[0], v[1], v[2]]
}

#[test]
fn the_model_keeps_positions_headings_mass_and_m() {
    let m = model(Actuator::Velocity, Format::Mjcf);
    assert_eq!(m.modules.len(), 6);
    // The structure origin is the centroid (0.1, 0.05).
    assert!((m.modules[0].position[0] + 0.1).abs() < 1e-15);
    assert!((m.modules[0].position[1] + 0.05).abs() < 1e-15);
    assert_eq!(m.modules[4].heading, 2.9);
    assert!((m.total_mass() - 6.0 * 0.253).abs() < 1e-12);
    let row = crate::kinematics::row(m.modules[2].position, 1.3, 0.028);
    assert_eq!(m.matrix[2], row);
    let e = m.modules[1].drive();
    let a = m.modules[1].axle();
    // a × z = e: a positive rotation about a rolls along +e.
    assert!((a[1] - e[0]).abs() < 1e-15 && (-a[0] - e[1]).abs() < 1e-15);
    // Stall torque at the wheel: η G k_t U / R_a.
    let s = PhysicsSettings::default();
    let stall = s.gearbox_efficiency * s.gear_ratio * s.torque_constant * s.supply_voltage
        / s.armature_resistance;
    assert!((m.stall_torque - stall).abs() < 1e-12);
}

#[test]
fn a_module_without_heading_or_clashing_names_is_refused() {
    let f = Formation::from_centers("tri", &[[0.0, 0.0], [0.1, 0.0], [0.05, 0.0866]]).unwrap();
    let mut g = f.with_headings(&[0.0, 1.0, 2.0]);
    g.modules[1].heading = None;
    let e = StructureModel::new(
        &g,
        &PhysicsSettings::default(),
        Actuator::Velocity,
        Format::Mjcf,
    )
    .unwrap_err();
    assert_eq!(
        e,
        ExportError::MissingHeading {
            index: 1,
            id: g.modules[1].id.clone()
        }
    );
    assert!(e.to_string().contains("modules[1].heading"), "{e}");
    let mut h = f.with_headings(&[0.0, 1.0, 2.0]);
    h.modules[0].id = "a".into();
    h.modules[1].id = "a_wheel".into();
    let e = StructureModel::new(
        &h,
        &PhysicsSettings::default(),
        Actuator::Velocity,
        Format::Urdf,
    )
    .unwrap_err();
    assert!(matches!(e, ExportError::NameClash { .. }), "{e:?}");
    assert!(Format::parse("sdf").is_err() && Actuator::parse("torque").is_err());
    assert_eq!(
        Format::from_extension(std::path::Path::new("a/b.urdf")),
        Some(Format::Urdf)
    );
}

#[test]
fn mjcf_has_one_wheel_joint_actuator_sensor_and_24_rollers_per_module() {
    for actuator in [Actuator::Velocity, Actuator::Motor] {
        let text = mjcf::render(&model(actuator, Format::Mjcf));
        let doc = Document::parse(&text).unwrap();
        let joints = elements(&doc, "joint");
        let wheels: Vec<_> = joints
            .iter()
            .filter(|j| j.attribute("name").unwrap().ends_with("_wheel"))
            .collect();
        assert_eq!(wheels.len(), 6);
        // Per module: suspension, wheel and 24 roller joints.
        assert_eq!(joints.len(), 6 * 26);
        for j in &wheels {
            assert_eq!(j.attribute("axis"), Some("0 1 0"));
        }
        let tag = match actuator {
            Actuator::Velocity => "velocity",
            Actuator::Motor => "motor",
        };
        let acts = elements(&doc, tag);
        assert_eq!(acts.len(), 6);
        assert_eq!(acts[0].attribute("name"), Some("m0_wheel"));
        assert_eq!(acts[0].attribute("joint"), Some("m0_wheel"));
        assert_eq!(elements(&doc, "jointvel").len(), 6);
        assert_eq!(elements(&doc, "freejoint").len(), 1);
        let spheres = elements(&doc, "geom")
            .into_iter()
            .filter(|g| g.attribute("type") == Some("sphere"))
            .count();
        assert_eq!(spheres, 6 * (WheelDesign::Rim.rollers() + CASTERS));
        let frictionless = elements(&doc, "geom")
            .into_iter()
            .filter(|g| g.attribute("condim") == Some("1"))
            .count();
        assert_eq!(frictionless, 6 * CASTERS, "the casters");
        // The headings read back exactly from the custom numerics.
        let h = elements(&doc, "numeric")
            .into_iter()
            .find(|n| n.attribute("name") == Some("m4_heading"))
            .unwrap();
        assert_eq!(h.attribute("data").unwrap().parse::<f64>().unwrap(), 2.9);
    }
}

#[test]
fn mjcf_wheel_frames_turn_by_the_heading_and_the_motor_is_the_dc_model() {
    let m = model(Actuator::Motor, Format::Mjcf);
    let text = mjcf::render(&m);
    let doc = Document::parse(&text).unwrap();
    for (i, module) in m.modules.iter().enumerate() {
        let body = elements(&doc, "body")
            .into_iter()
            .find(|b| b.attribute("name") == Some(&format!("{}_wheel_link", module.id)))
            .unwrap();
        let aa: Vec<f64> = body
            .attribute("axisangle")
            .unwrap()
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        assert_eq!(aa, vec![0.0, 0.0, 1.0, module.heading], "module {i}");
    }
    let motor = elements(&doc, "motor")[0];
    let gear: f64 = motor.attribute("gear").unwrap().parse().unwrap();
    assert_eq!(gear, m.motor.torque_per_volt());
    let joint = elements(&doc, "joint")
        .into_iter()
        .find(|j| j.attribute("name") == Some("m0_wheel"))
        .unwrap();
    let damping: f64 = joint.attribute("damping").unwrap().parse().unwrap();
    assert_eq!(damping, m.motor.damping());
    let armature: f64 = joint.attribute("armature").unwrap().parse().unwrap();
    assert!((armature - 0.01).abs() < 1e-15, "G² J_rotor = 1000² · 1e-8");
}

#[test]
fn mjcf_suspension_holds_the_static_load_at_the_nominal_height_and_roller_friction_is_hard() {
    let m = model(Actuator::Motor, Format::Mjcf);
    let text = mjcf::render(&m);
    let doc = Document::parse(&text).unwrap();
    let joints = elements(&doc, "joint");
    let attr = |j: &Node, a: &str| -> f64 { j.attribute(a).unwrap().parse().unwrap() };
    let springs: Vec<_> = joints
        .iter()
        .filter(|j| j.attribute("name").unwrap().ends_with("_suspension"))
        .collect();
    assert_eq!(springs.len(), 6);
    for j in &springs {
        assert_eq!(j.attribute("type"), Some("slide"));
        assert_eq!(j.attribute("axis"), Some("0 0 1"));
        // At the nominal height (q = 0) the spring pushes the wheel down with the wheel's share
        // of the weight, so the structure stands where the kinematic model puts it.
        let force = -attr(j, "stiffness") * (0.0 - attr(j, "springref"));
        assert!((force + m.wheel_load()).abs() < 1e-12, "{force} N");
        assert!((attr(j, "springref") + mjcf::SUSPENSION_DEFLECTION).abs() < 1e-15);
        let mass = m.wheel_load() / m.gravity;
        let zeta = attr(j, "damping") / (2.0 * (attr(j, "stiffness") * mass).sqrt());
        assert!(
            (zeta - mjcf::SUSPENSION_DAMPING_RATIO).abs() < 1e-12,
            "ζ = {zeta}"
        );
    }
    let rollers: Vec<_> = joints
        .iter()
        .filter(|j| j.attribute("frictionloss").is_some())
        .collect();
    assert_eq!(rollers.len(), 6 * 24);
    for j in rollers {
        let imp: Vec<f64> = j
            .attribute("solimpfriction")
            .unwrap()
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        assert_eq!(imp[..2], [mjcf::FRICTION_IMPEDANCE; 2]);
        assert!(attr(j, "frictionloss") > 0.0);
    }
}

#[test]
fn urdf_tree_axes_inertias_and_ros2_control() {
    let m = model(Actuator::Velocity, Format::Urdf);
    let text = urdf::render(&m);
    let doc = Document::parse(&text).unwrap();
    let links = elements(&doc, "link")
        .into_iter()
        .filter(|l| l.parent().is_some_and(|p| p.has_tag_name("robot")))
        .collect::<Vec<_>>();
    assert_eq!(links.len(), 1 + 6 * (2 + WheelDesign::Ball.rollers()));
    assert_eq!(links[0].attribute("name"), Some("base_link"));
    // Every link has an inertial with a positive mass; the masses sum to n·module_mass.
    let mut total = 0.0;
    for l in &links {
        let mass = l
            .descendants()
            .find(|n| n.has_tag_name("mass"))
            .and_then(|n| n.attribute("value"))
            .unwrap()
            .parse::<f64>()
            .unwrap();
        assert!(mass > 0.0);
        total += mass;
    }
    assert!((total - 6.0 * 0.253).abs() < 1e-12, "{total}");
    let joints: Vec<_> = elements(&doc, "joint")
        .into_iter()
        .filter(|j| j.parent().is_some_and(|p| p.has_tag_name("robot")))
        .collect();
    for module in &m.modules {
        let j = joints
            .iter()
            .find(|j| j.attribute("name") == Some(&format!("{}_wheel", module.id)))
            .unwrap();
        assert_eq!(j.attribute("type"), Some("continuous"));
        let origin = j.children().find(|n| n.has_tag_name("origin")).unwrap();
        let rpy = parse3(origin.attribute("rpy").unwrap());
        let axis = parse3(
            j.children()
                .find(|n| n.has_tag_name("axis"))
                .unwrap()
                .attribute("xyz")
                .unwrap(),
        );
        // The axis in the module frame: yaw by rpy[2] applied to the joint-frame axis.
        let (s, c) = rpy[2].sin_cos();
        let world = [c * axis[0] - s * axis[1], s * axis[0] + c * axis[1]];
        let a = module.axle();
        assert!((world[0] - a[0]).abs() < 1e-15 && (world[1] - a[1]).abs() < 1e-15);
    }
    let rollers = joints
        .iter()
        .filter(|j| j.attribute("name").unwrap().ends_with("_joint"))
        .count();
    assert_eq!(rollers, 6 * WheelDesign::Ball.rollers());
    let rc = elements(&doc, "ros2_control");
    assert_eq!(rc.len(), 1);
    let commands: Vec<_> = rc[0]
        .descendants()
        .filter(|n| n.has_tag_name("command_interface"))
        .collect();
    assert_eq!(commands.len(), 6);
    assert!(commands
        .iter()
        .all(|c| c.attribute("name") == Some("velocity")));
}

#[test]
fn odd_module_ids_are_escaped_in_both_formats() {
    let mut f = rectangle();
    f.modules[0].id = "a<&\"'>".into();
    f.name = "x\u{1}y".into();
    for format in [Format::Mjcf, Format::Urdf] {
        let m = StructureModel::new(&f, &PhysicsSettings::default(), Actuator::Velocity, format)
            .unwrap();
        let text = render(&m);
        let doc = Document::parse(&text).unwrap();
        assert!(doc
            .descendants()
            .any(|n| n.attribute("name") == Some("a<&\"'>_wheel")));
    }
}

#[test]
fn the_module_centre_of_mass_is_at_the_settings_height() {
    let m = model(Actuator::Velocity, Format::Mjcf);
    let com = (m.body_mass * m.body_height + m.wheel.mass() * m.wheel.radius)
        / (m.body_mass + m.wheel.mass());
    assert!((com - PhysicsSettings::default().com_height).abs() < 1e-15);
    let low = PhysicsSettings {
        com_height: 0.01,
        ..PhysicsSettings::default()
    };
    let e = StructureModel::new(&rectangle(), &low, Actuator::Velocity, Format::Mjcf).unwrap_err();
    assert!(e.to_string().contains("com_height"), "{e}");
}

#[test]
fn casters_hang_above_the_floor_inside_the_module() {
    for c in caster_centers(0.1) {
        assert!((c[2] - CASTER_RADIUS - CASTER_CLEARANCE).abs() < 1e-15);
        assert!(
            c[0].hypot(c[1]) + CASTER_RADIUS < 0.05,
            "inside the module's disk"
        );
        assert!(c[0].hypot(c[1]) > 0.028, "clear of the wheel");
    }
}

#[test]
fn export_is_deterministic_and_the_settings_reach_the_file() {
    let s = PhysicsSettings {
        wheel_friction: 0.05,
        gravity: 9.0,
        ..PhysicsSettings::default()
    };
    let a = export(&rectangle(), Format::Mjcf, &s, Actuator::Velocity).unwrap();
    let b = export(&rectangle(), Format::Mjcf, &s, Actuator::Velocity).unwrap();
    assert_eq!(a, b);
    let doc = Document::parse(&a).unwrap();
    let floor = elements(&doc, "geom")
        .into_iter()
        .find(|g| g.attribute("name") == Some("floor"))
        .unwrap();
    assert!(floor.attribute("friction").unwrap().starts_with("0.05 "));
    let option = elements(&doc, "option")[0];
    assert_eq!(option.attribute("gravity"), Some("0 0 -9"));
    let u = export(&rectangle(), Format::Urdf, &s, Actuator::Velocity).unwrap();
    assert!(u.contains("<lateral_friction value=\"0.05\"/>"));
}
