//! Scenario tests with the object: caging, leaving an object behind, contact forces in the docks.

use super::object::ground_friction;
use super::tests::{speeds, DT, R};
use super::*;

/// Six modules in a hexagon ring of circumradius d (neighbours docked), tangential wheels.
pub(super) fn ring() -> (Vec<[f64; 2]>, Vec<f64>) {
    let d = 0.1;
    let mut p = Vec::new();
    let mut th = Vec::new();
    for k in 0..6 {
        let a = k as f64 * std::f64::consts::FRAC_PI_3;
        p.push([d * a.cos(), d * a.sin()]);
        th.push(a + std::f64::consts::FRAC_PI_2);
    }
    (p, th)
}

pub(super) fn cylinder(at: [f64; 2]) -> ObjectSpec {
    ObjectSpec {
        shape: ObjectShape::Cylinder { radius: 0.04 },
        mass: 0.3,
        ground_friction: 0.4,
        pose: [at[0], at[1], 0.0],
    }
}

fn ring_with(object: ObjectSpec) -> DynamicStructure {
    let (p, th) = ring();
    DynamicStructure::new(
        &p,
        &th,
        R,
        &PhysicsSettings::default(),
        [0.0; 3],
        0.0,
        Some(object),
    )
    .unwrap()
}

#[test]
fn a_caged_cylinder_travels_with_the_ring_and_an_outside_one_stays() {
    let (p, th) = ring();
    let w = speeds(&p, &th, [0.05, 0.0, 0.0]);
    let mut caged = ring_with(cylinder([0.0, 0.0]));
    let mut outside = ring_with(cylinder([0.0, 0.3]));
    let mut worst: f64 = 0.0;
    for _ in 0..1000 {
        let a = caged.advance(&w, DT).unwrap();
        outside.advance(&w, DT).unwrap();
        let o = a.object_pose.unwrap();
        worst = worst.max((o[0] - a.pose[0]).hypot(o[1] - a.pose[1]));
    }
    let pose = caged.pose();
    assert!(pose[0] > 0.4, "the ring moved {pose:?}");
    // The hole's free radius is d − d/2 = 0.05 m; the cylinder's centre stays within 0.05 − 0.04.
    assert!(
        worst < 0.0105,
        "the cylinder left the ring: {worst} m from its centre"
    );
    let left = outside.object_pose().unwrap();
    assert!(
        left[0].hypot(left[1] - 0.3) < 1e-6,
        "the outside cylinder moved to {left:?}"
    );
    let far = outside.pose();
    assert!((far[0] - left[0]).hypot(far[1] - left[1]) > 0.4);
    // Pushing 1.2 N of friction through the ring is more than the magnets hold.
    assert!(caged.totals().dock_failures > 0);
    assert_eq!(
        outside.totals().dock_failures,
        0,
        "{:?}",
        outside.dock_peaks()
    );
}

#[test]
fn contact_forces_on_the_modules_balance_the_object() {
    // The ring pushes the cylinder from standstill: per step, the object's momentum change is its
    // ground friction plus the reaction of the contact forces we attribute to the modules.
    let (p, th) = ring();
    let w = speeds(&p, &th, [0.05, 0.02, 0.0]);
    let mut sim = ring_with(cylinder([0.0, 0.0]));
    let h = sim.physics_step();
    let mut checked = 0;
    for _ in 0..1500 {
        let o = sim.object.as_ref().unwrap();
        let (spec, body, inertia) = (o.spec.clone(), o.body, o.inertia);
        let b = &sim.world.bodies[body];
        let (v0, w0) = (b.linvel(), b.angvel());
        let (friction, _) = ground_friction(&spec, 9.81, [v0.x, v0.y], w0, inertia, 0.001, h);
        sim.advance(&w, h).unwrap();
        let v1 = sim.world.bodies[body].linvel();
        let mut wrenches = vec![[0.0; 3]; 6];
        sim.contact_wrenches(&mut wrenches);
        let on_modules = wrenches
            .iter()
            .fold([0.0, 0.0], |a, w| [a[0] + w[0], a[1] + w[1]]);
        let push = [
            spec.mass * (v1.x - v0.x) / h - friction[0],
            spec.mass * (v1.y - v0.y) / h - friction[1],
        ];
        let size = push[0].hypot(push[1]);
        if size > 0.05 {
            checked += 1;
            let err = (push[0] + on_modules[0]).hypot(push[1] + on_modules[1]);
            assert!(
                err < 1e-6 * size.max(1.0),
                "object push {push:?} vs modules {on_modules:?}"
            );
        }
    }
    assert!(
        checked > 100,
        "the ring never pushed the cylinder ({checked} steps)"
    );
}

#[test]
fn the_rectangle_pushes_a_box_ahead_of_it() {
    let (p, th) = super::tests::rectangle();
    let square = ObjectSpec {
        shape: ObjectShape::Polygon {
            vertices: vec![[-0.04, -0.04], [0.04, -0.04], [0.04, 0.04], [-0.04, 0.04]],
        },
        mass: 0.1,
        ground_friction: 0.3,
        pose: [0.2, 0.0, 0.0],
    };
    let s = PhysicsSettings::default();
    let mut sim =
        DynamicStructure::new(&p, &th, R, &s, [0.0; 3], 0.0, Some(square.clone())).unwrap();
    let w = speeds(&p, &th, [0.05, 0.0, 0.0]);
    for _ in 0..600 {
        sim.advance(&w, DT).unwrap();
    }
    let o = sim.object_pose().unwrap();
    let pose = sim.pose();
    assert!(o[0] > 0.2 + 0.15, "the box was not pushed: {o:?}");
    assert!(
        o[0] - pose[0] > 0.15 && o[0] - pose[0] < 0.2,
        "box {o:?}, structure {pose:?}"
    );
    assert!(sim.totals().energy.object_friction > 0.0);
    // Starting inside a module is refused.
    let inside = ObjectSpec {
        pose: [0.1, 0.05, 0.0],
        ..square
    };
    assert!(matches!(
        DynamicStructure::new(&p, &th, R, &s, [0.0; 3], 0.0, Some(inside)),
        Err(PhysicsError::Object { .. })
    ));
}

#[test]
fn runs_with_contacts_repeat_bit_for_bit() {
    let run = || {
        let (p, th) = ring();
        let mut sim = ring_with(cylinder([0.005, -0.003]));
        let mut trace = Vec::new();
        for k in 0..400 {
            let t = k as f64 * DT;
            let w = speeds(
                &p,
                &th,
                [0.05 * (0.5 * t).cos(), 0.04 * (0.7 * t).sin(), 0.2],
            );
            let step = sim.advance(&w, DT).unwrap();
            trace.extend(step.pose.map(f64::to_bits));
            trace.extend(step.object_pose.unwrap().map(f64::to_bits));
        }
        (trace, sim.totals().clone(), sim.dock_peaks().to_vec())
    };
    assert_eq!(run(), run());
}

#[test]
fn a_structure_alone_moves_bit_for_bit_as_with_an_untouched_object() {
    // Alone, the ring carries no colliders and its world no constraint passes; with an object
    // far away it keeps both. Until they touch, the two must integrate identically.
    let (p, th) = ring();
    let s = PhysicsSettings::default();
    let mut alone = DynamicStructure::new(&p, &th, R, &s, [0.0; 3], 0.0, None).unwrap();
    let mut far = ring_with(cylinder([5.0, 5.0]));
    for k in 0..400 {
        let t = k as f64 * DT;
        let w = speeds(&p, &th, [0.05 * t.cos(), 0.04 * t.sin(), 0.3]);
        let (a, b) = (alone.advance(&w, DT).unwrap(), far.advance(&w, DT).unwrap());
        assert_eq!((a.pose, a.twist), (b.pose, b.twist), "period {k}");
        assert_eq!(a.wheel_speeds, b.wheel_speeds, "period {k}");
        assert_eq!(a.figures.dock_failures, b.figures.dock_failures);
    }
}
