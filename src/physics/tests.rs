//! Scenario tests of the dynamic plant: momentum, the zero-slip limit, slip, docks, energy, determinism.

use super::*;
use crate::kinematics;

pub(super) const R: f64 = 0.028;
pub(super) const DT: f64 = 0.01;

/// The 2×3 rectangle and headings near its optimum.
pub(super) fn rectangle() -> (Vec<[f64; 2]>, Vec<f64>) {
    let mut p = Vec::new();
    for y in [-0.05, 0.05] {
        for x in [-0.1, 0.0, 0.1] {
            p.push([x, y]);
        }
    }
    let degrees = [120.0f64, 0.0, 60.0, 60.0, 180.0, 120.0];
    (p, degrees.iter().map(|d| d.to_radians()).collect())
}

/// Ω = M V for a structure-frame twist V.
pub(super) fn speeds(p: &[[f64; 2]], th: &[f64], v: [f64; 3]) -> Vec<f64> {
    let mut w = vec![0.0; p.len()];
    kinematics::wheel_speeds(p, th, R, v, &mut w);
    w
}

/// The pose reached from `start` after `t` s at constant structure-frame twist `v`.
pub(super) fn kinematic_pose(start: [f64; 3], v: [f64; 3], t: f64) -> [f64; 3] {
    let a = v[2] * t;
    let (dx, dy) = if v[2].abs() < 1e-12 {
        (v[0] * t, v[1] * t)
    } else {
        let (s, c) = a.sin_cos();
        (
            (s * v[0] - (1.0 - c) * v[1]) / v[2],
            ((1.0 - c) * v[0] + s * v[1]) / v[2],
        )
    };
    let (s, c) = start[2].sin_cos();
    [
        start[0] + c * dx - s * dy,
        start[1] + s * dx + c * dy,
        start[2] + a,
    ]
}

/// A figure-eight-like twist (structure frame) whose wheel speeds stay within the paper's v_max.
pub(super) fn figure_eight(t: f64) -> [f64; 3] {
    let w = std::f64::consts::TAU / 20.0;
    [
        0.04 * (w * t).cos(),
        0.03 * (2.0 * w * t).cos(),
        0.15 * (w * t).sin(),
    ]
}

fn plant(settings: &PhysicsSettings) -> DynamicStructure {
    let (p, th) = rectangle();
    DynamicStructure::new(&p, &th, R, settings, [0.0; 3], 0.0, None).unwrap()
}

#[test]
fn unpowered_frictionless_structure_coasts_at_constant_twist() {
    let s = PhysicsSettings {
        wheel_friction: 0.0,
        rolling_resistance: 0.0,
        ..PhysicsSettings::default()
    };
    let mut sim = plant(&s);
    let v = [0.03, -0.02, 0.2];
    sim.set_twist(v);
    let start = sim.pose();
    // The wheels spin under their loops but cannot push.
    let setpoints = [1.0, -2.0, 0.5, 0.0, 2.0, -1.0];
    for _ in 0..500 {
        sim.advance(&setpoints, DT).unwrap();
    }
    // The centre of mass is the origin here: it moves in a straight line while the body spins.
    let pose = sim.pose();
    let expect = [start[0] + 0.03 * 5.0, start[1] - 0.02 * 5.0, 0.2 * 5.0];
    for k in 0..2 {
        assert!(
            (pose[k] - expect[k]).abs() < 1e-9,
            "pose {pose:?} vs {expect:?}"
        );
    }
    // rapier composes the rotation increments with a normalized small-angle update.
    assert!(
        (pose[2] - expect[2]).abs() < 1e-7,
        "heading {} vs {}",
        pose[2],
        expect[2]
    );
    let tw = sim.twist();
    assert!((tw[2] - 0.2).abs() < 1e-12);
    let speed = tw[0].hypot(tw[1]);
    assert!((speed - 0.03f64.hypot(0.02)).abs() < 1e-12, "speed {speed}");
    assert_eq!(sim.totals().energy.traction_work, 0.0);
}

#[test]
fn high_friction_stiff_motors_follow_the_kinematic_model() {
    let s = PhysicsSettings {
        wheel_friction: 2.0,
        rotor_inertia: 1e-9,
        speed_kp: 4.0,
        speed_ki: 200.0,
        ..PhysicsSettings::default()
    };
    let mut sim = plant(&s);
    let (p, th) = rectangle();
    let v = [0.03, 0.01, 0.1];
    let w = speeds(&p, &th, v);
    for _ in 0..200 {
        sim.advance(&w, DT).unwrap();
    }
    let tw = sim.twist();
    for k in 0..3 {
        assert!(
            (tw[k] - v[k]).abs() <= 0.01 * v[k].abs(),
            "twist {tw:?} vs {v:?}"
        );
    }
    let start = sim.pose();
    for _ in 0..1000 {
        sim.advance(&w, DT).unwrap();
    }
    let expect = kinematic_pose(start, v, 10.0);
    let pose = sim.pose();
    let err = (pose[0] - expect[0]).hypot(pose[1] - expect[1]);
    assert!(err < 1e-3, "position error {err} m: {pose:?} vs {expect:?}");
    assert!((pose[2] - expect[2]).abs() < 1e-3 / 0.1);
    assert!(sim.totals().slip_fraction() < 0.01);
}

/// Slip fraction of 3 s of hard acceleration and reversal at friction `mu`.
fn slip_fraction(mu: f64) -> f64 {
    let s = PhysicsSettings {
        wheel_friction: mu,
        ..PhysicsSettings::default()
    };
    let mut sim = plant(&s);
    let (p, th) = rectangle();
    let forward = speeds(&p, &th, [0.06, 0.0, 0.3]);
    let back: Vec<f64> = forward.iter().map(|w| -w).collect();
    for k in 0..300 {
        let w = if (k / 50) % 2 == 0 { &forward } else { &back };
        sim.advance(w, DT).unwrap();
    }
    sim.totals().slip_fraction()
}

#[test]
fn slip_grows_as_friction_drops() {
    let mus = [0.8, 0.3, 0.15, 0.08, 0.04, 0.02];
    let fractions: Vec<f64> = mus.iter().map(|&m| slip_fraction(m)).collect();
    eprintln!("slip fractions {fractions:?}");
    for k in 1..fractions.len() {
        assert!(
            fractions[k] >= fractions[k - 1],
            "not monotone: {mus:?} → {fractions:?}"
        );
    }
    assert!(fractions[0] < 0.05, "{fractions:?}");
    assert!(fractions[fractions.len() - 1] > 0.5, "{fractions:?}");
}

/// Pose, largest slip speed and sliding wheel-substeps of 4 s of gentle driving at friction `mu`.
fn gentle_run(mu: f64) -> ([f64; 3], f64, usize) {
    let s = PhysicsSettings {
        wheel_friction: mu,
        ..PhysicsSettings::default()
    };
    let mut sim = plant(&s);
    let (p, th) = rectangle();
    for k in 0..400 {
        // Ramp up to 2 cm/s and 0.1 rad/s over 2 s, then hold.
        let ramp = (k as f64 * DT / 2.0).min(1.0);
        let w = speeds(&p, &th, [0.02 * ramp, 0.01 * ramp, 0.1 * ramp]);
        sim.advance(&w, DT).unwrap();
    }
    let t = sim.totals();
    (sim.pose(), t.max_slip_speed, t.slipped_wheel_substeps)
}

#[test]
fn a_gripping_wheel_creeps_the_same_at_any_friction() {
    // The small-slip stiffness is the tyre's: while no wheel reaches μN, μ changes nothing.
    let (pose_high, creep_high, slid_high) = gentle_run(0.8);
    let (pose_low, creep_low, slid_low) = gentle_run(0.05);
    assert_eq!((slid_high, slid_low), (0, 0), "a wheel slid");
    assert!(creep_high > 0.0);
    assert!(
        (creep_low - creep_high).abs() <= 1e-12 * creep_high,
        "creep {creep_low} at μ = 0.05 vs {creep_high} at μ = 0.8"
    );
    for k in 0..3 {
        assert!(
            (pose_low[k] - pose_high[k]).abs() < 1e-12,
            "{pose_low:?} vs {pose_high:?}"
        );
    }
}

#[test]
fn wheels_fighting_break_a_dock_and_an_ordinary_run_does_not() {
    let p = [[-0.1, 0.0], [0.0, 0.0], [0.1, 0.0]];
    let th = [std::f64::consts::FRAC_PI_2; 3];
    let s = PhysicsSettings::default();
    let mut sim = DynamicStructure::new(&p, &th, R, &s, [0.0; 3], 0.0, None).unwrap();
    // The end wheels push +y, the middle one −y: no net wrench, bending at both docks.
    let mut failures = 0;
    for _ in 0..100 {
        failures += sim
            .advance(&[2.0, -4.0, 2.0], DT)
            .unwrap()
            .figures
            .dock_failures;
    }
    eprintln!("peaks {:?}", sim.dock_peaks());
    assert!(failures >= 1);
    assert_eq!(failures, sim.totals().dock_failures);
    let k = sim.dock_failed().iter().position(|f| *f).unwrap();
    assert!(sim.dock_peaks()[k].shear_torque > s.dock_shear_torque_limit);
    // The ordinary run: the rectangle on the figure-eight.
    let mut sim = plant(&s);
    let (p, th) = rectangle();
    for k in 0..2000 {
        let w = speeds(&p, &th, figure_eight(k as f64 * DT));
        assert_eq!(sim.advance(&w, DT).unwrap().figures.dock_failures, 0);
    }
    eprintln!("ordinary peaks {:?}", sim.dock_peaks());
    assert_eq!(sim.totals().dock_failures, 0);
    assert!(sim.dock_failed().iter().all(|f| !f));
}

#[test]
fn electrical_energy_balances_losses_and_work() {
    let mut sim = plant(&PhysicsSettings::default());
    let (p, th) = rectangle();
    let mut electrical = 0.0;
    let mut copper = 0.0;
    for k in 0..1000 {
        let w = speeds(&p, &th, figure_eight(k as f64 * DT));
        let step = sim.advance(&w, DT).unwrap();
        electrical += step.figures.electrical_energy;
        copper += step.figures.copper_loss;
    }
    let e = sim.totals().energy;
    eprintln!("{e:?}");
    assert!((e.electrical - electrical).abs() < 1e-9 * electrical);
    assert!((e.copper - copper).abs() < 1e-9 * copper);
    assert!(e.electrical > 0.0 && e.copper > 0.0 && e.traction_work > 0.0);
    assert!(
        e.wheel_residual().abs() < 1e-9 * e.electrical,
        "wheel side {}",
        e.wheel_residual()
    );
    assert!(
        e.body_residual().abs() < 1e-6 * e.traction_work,
        "body side {}",
        e.body_residual()
    );
    assert!(e.slip >= 0.0 && e.lateral_loss >= 0.0 && e.viscous > 0.0);
}

#[test]
fn identical_runs_give_identical_bits() {
    let run = || {
        let mut sim = plant(&PhysicsSettings::default());
        let (p, th) = rectangle();
        let mut trace = Vec::new();
        for k in 0..300 {
            let w = speeds(&p, &th, figure_eight(k as f64 * DT));
            let step = sim.advance(&w, DT).unwrap();
            trace.extend(step.pose.map(f64::to_bits));
            trace.push(step.figures.electrical_energy.to_bits());
        }
        (trace, sim.totals().clone())
    };
    let (a, ta) = run();
    let (b, tb) = run();
    assert_eq!(a, b);
    assert_eq!(ta, tb);
}

#[test]
fn bad_inputs_are_rejected() {
    let s = PhysicsSettings::default();
    let (p, th) = rectangle();
    assert!(matches!(
        DynamicStructure::new(&p, &th[..5], R, &s, [0.0; 3], 0.0, None),
        Err(PhysicsError::Structure { .. })
    ));
    assert!(matches!(
        DynamicStructure::new(&p, &th, R, &s, [0.0; 3], 3.0, None),
        Err(PhysicsError::Payload { .. })
    ));
    let overlapping = [[0.0, 0.0], [0.05, 0.0]];
    assert!(DynamicStructure::new(&overlapping, &[0.0, 0.0], R, &s, [0.0; 3], 0.0, None).is_err());
    let mut sim = plant(&s);
    assert!(matches!(
        sim.advance(&[0.0; 5], DT),
        Err(PhysicsError::Input { .. })
    ));
    assert!(matches!(
        sim.advance(&[0.0; 6], 0.003),
        Err(PhysicsError::Input { .. })
    ));
    let heavy = plant(&s);
    let loaded = DynamicStructure::new(&p, &th, R, &s, [0.0; 3], 1.2, None).unwrap();
    assert!((loaded.mass() - heavy.mass() - 1.2).abs() < 1e-12);
    assert!(loaded.inertia() > heavy.inertia());
}

#[test]
fn a_formation_builds_the_same_plant() {
    let f = crate::formation::families::grid(2, 3).unwrap();
    assert!(
        DynamicStructure::from_formation(&f, &PhysicsSettings::default(), [0.0; 3], 0.0, None)
            .is_err()
    );
    let (p, th) = rectangle();
    // grid(2, 3) lists its modules in its own order: match headings by position.
    let headings: Vec<f64> = f
        .positions()
        .iter()
        .map(|q| {
            th[p.iter()
                .position(|r| (r[0] - q[0]).hypot(r[1] - q[1]) < 1e-9)
                .unwrap()]
        })
        .collect();
    let mut a = DynamicStructure::from_formation(
        &f.with_headings(&headings),
        &PhysicsSettings::default(),
        [0.0; 3],
        0.0,
        None,
    )
    .unwrap();
    assert_eq!(a.docks().len(), 7);
    let mut b = plant(&PhysicsSettings::default());
    let v = [0.02, 0.01, 0.1];
    let (wa, wb) = (speeds(&f.positions(), &headings, v), speeds(&p, &th, v));
    for _ in 0..100 {
        a.advance(&wa, DT).unwrap();
        b.advance(&wb, DT).unwrap();
    }
    let (pa, pb) = (a.pose(), b.pose());
    assert!(
        (pa[0] - pb[0]).hypot(pa[1] - pb[1]) < 1e-9 && (pa[2] - pb[2]).abs() < 1e-9,
        "{pa:?} vs {pb:?}"
    );
}

#[test]
fn a_thousandfold_stiffer_tyre_stays_stable_at_the_motor_step() {
    // traction_stiffness 1.6e5 s/m: C h / m ≈ 1.6e4 per module, far past explicit stability.
    let stiff = PhysicsSettings {
        traction_stiffness: 1.6e5,
        ..PhysicsSettings::default()
    };
    let (p, th) = rectangle();
    let mut a = plant(&stiff);
    let mut b = plant(&PhysicsSettings::default());
    for k in 0..500 {
        let w = speeds(&p, &th, figure_eight(k as f64 * DT));
        let sa = a.advance(&w, DT).unwrap();
        b.advance(&w, DT).unwrap();
        assert!(
            sa.twist.iter().all(|v| v.abs() < 1.0),
            "blew up at period {k}: {:?}",
            sa.twist
        );
    }
    let (pa, pb) = (a.pose(), b.pose());
    assert!(
        (pa[0] - pb[0]).hypot(pa[1] - pb[1]) < 1e-3,
        "{pa:?} vs {pb:?}"
    );
    assert!(a.totals().energy.wheel_residual().abs() < 1e-9 * a.totals().energy.electrical);
}

#[test]
fn wheel_loads_sum_to_the_weight_and_follow_an_off_centre_payload() {
    let (p, th) = rectangle();
    let centred = PhysicsSettings::default();
    let sim = DynamicStructure::new(&p, &th, R, &centred, [0.0; 3], 1.2, None).unwrap();
    let weight = centred.gravity * (6.0 * centred.module_mass + 1.2);
    let n = sim.wheel_loads();
    assert!((n.iter().sum::<f64>() - weight).abs() < 1e-12 * weight);
    assert!(n.iter().all(|v| (v - weight / 6.0).abs() < 1e-9), "{n:?}");
    // 1.2 kg shifted 5 cm towards +x: the centre of mass moves by 1.2·0.05 / m_total.
    let s = PhysicsSettings {
        payload_offset: [0.05, 0.0],
        ..PhysicsSettings::default()
    };
    let sim = DynamicStructure::new(&p, &th, R, &s, [0.0; 3], 1.2, None).unwrap();
    let com = sim.centre_of_mass();
    let expect = 1.2 * 0.05 / (6.0 * s.module_mass + 1.2);
    assert!(
        (com[0] - expect).abs() < 1e-12 && com[1].abs() < 1e-12,
        "{com:?}"
    );
    let n = sim.wheel_loads();
    assert!((n.iter().sum::<f64>() - weight).abs() < 1e-12 * weight);
    let moment: f64 = n.iter().zip(&p).map(|(f, r)| f * r[0]).sum();
    assert!((moment - weight * expect).abs() < 1e-12 * weight, "{n:?}");
    // Modules 2 and 5 sit at x = +0.1 m, 0 and 3 at −0.1 m.
    assert!(
        n[2] > n[1] && n[1] > n[0] && (n[2] - n[5]).abs() < 1e-12,
        "{n:?}"
    );
    assert!((sim.mass() - (6.0 * s.module_mass + 1.2)).abs() < 1e-12);
}

#[test]
fn accelerating_moves_load_to_the_trailing_wheels() {
    let (p, th) = rectangle();
    let forward = speeds(&p, &th, [0.05, 0.0, 0.0]);
    let loads_after_start = |com_height: f64| {
        let s = PhysicsSettings {
            com_height,
            ..PhysicsSettings::default()
        };
        let mut sim = plant(&s);
        sim.advance(&forward, DT).unwrap();
        sim.wheel_loads().to_vec()
    };
    let flat = loads_after_start(0.0);
    assert!(flat.iter().all(|v| (v - flat[0]).abs() < 1e-12), "{flat:?}");
    let tall = loads_after_start(0.03);
    // Accelerating along +x: the −x wheels (0, 3) gain what the +x wheels (2, 5) lose.
    assert!(
        tall[0] > flat[0] && tall[2] < flat[2],
        "{tall:?} vs {flat:?}"
    );
    let sum: f64 = tall.iter().sum();
    assert!((sum - flat.iter().sum::<f64>()).abs() < 1e-12 * sum);
}

#[test]
fn the_ledger_by_destination_closes_and_the_periods_add_up_to_the_run() {
    let mut sim = plant(&PhysicsSettings::default());
    let (p, th) = rectangle();
    let mut periods = EnergyLedger::default();
    for k in 0..1500 {
        let w = speeds(&p, &th, figure_eight(k as f64 * DT));
        periods = periods.plus(&sim.advance(&w, DT).unwrap().figures.energy);
    }
    let e = sim.totals().energy;
    let parts = e.copper + e.drivetrain() + e.rim_work() + e.wheel_kinetic + e.wheel_numerical;
    assert!(
        (e.electrical - parts).abs() < 1e-9 * e.electrical,
        "{} vs {parts}",
        e.electrical
    );
    let rim = e.slip + e.lateral_loss + e.structure_work();
    assert!((e.rim_work() - rim).abs() < 1e-12 * e.rim_work());
    // Without an object the structure's work is its kinetic energy and integrator loss.
    let body = e.body_kinetic + e.body_numerical;
    assert!(
        (e.structure_work() - body).abs() < 1e-6 * e.rim_work(),
        "{e:?}"
    );
    assert!(
        e.rim_work() > 0.0 && e.rim_work() < 0.1 * e.electrical,
        "{e:?}"
    );
    for (a, b) in [
        (periods.electrical, e.electrical),
        (periods.rim_work(), e.rim_work()),
        (periods.drivetrain(), e.drivetrain()),
        (periods.slip, e.slip),
    ] {
        assert!((a - b).abs() < 1e-9 * e.electrical, "{a} vs {b}");
    }
}
