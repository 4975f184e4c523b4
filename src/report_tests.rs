//! Tests that pin what the report builders write: every key of the result file's `optimization`
//! and `energy_check` objects, the simulation and settings maps, and the check's verdicts.

use super::*;
use crate::formation::families;
use crate::objective::Method;
use crate::optimize::Origin;
use crate::sim::energy_check::{run, EnergyCheckLevel};
use crate::sim::PlantModel;

fn quick_check() -> EnergyCheck {
    let f = families::grid(2, 3).unwrap();
    let th = [0.3, 1.9, 2.6, 0.8, 1.2, 2.2];
    run(
        &f.positions(),
        &th,
        f.wheel_radius,
        &crate::sim::StructureBody::of(&f),
        EnergyCheckLevel::Quick,
        false,
    )
    .unwrap()
}

fn extras(electrical_energy: f64) -> ExtrasTotals {
    ExtrasTotals {
        electrical_energy,
        copper_loss_energy: 0.25,
        peak_current: 0.5,
        max_slip_speed: 0.002,
        slipped_wheel_substeps: 1,
        wheel_substeps: 4,
        dock_failures: 2,
        ledger: crate::physics::EnergyLedger {
            gearbox: 1.0,
            viscous: 0.5,
            slip: 0.125,
            traction_work: 0.375,
            lateral_loss: 0.0625,
            wheel_kinetic: 0.03125,
            wheel_numerical: 0.015625,
            ..Default::default()
        },
    }
}

#[test]
fn the_energy_check_object_copies_the_optimal_run_and_compares_the_baseline() {
    let c = quick_check();
    let (opt, base) = (&c.optimal, c.baseline.as_ref().unwrap());
    assert!(opt.report.bound_holds && base.report.bound_holds);
    let m = energy_check_json(&c);
    assert_eq!(m["mode"], json!("quick"));
    assert_eq!(m["trajectory"], json!(c.trajectory.to_string()));
    assert_eq!(m["settings"]["dt"], json!(c.settings.dt));
    assert_eq!(m["bound_holds"], json!(true));
    assert_eq!(m["energy"], json!(opt.report.energy));
    assert_eq!(m["rms_error"], json!(opt.report.rms_error));
    assert_eq!(m["sigma_max_squared"], json!(opt.structure.sigma_max_sq()));
    let worst = opt.sweep.translation_max_exact;
    assert_eq!(m["worst_case_translation_energy"], json!(worst));
    assert_eq!(m["worst_case_rotation_energy"], json!(opt.sweep.rotation));
    let saving = 1.0 - opt.report.energy / base.report.energy;
    assert_eq!(m["energy_saving_vs_baseline"], json!(saving));
    assert!(!m.contains_key("model") && !m.contains_key("electrical_saving_vs_baseline"));
    let b = &m["baseline"];
    assert_eq!(b["configuration"], json!(base.configuration.name));
    assert_eq!(b["headings"], json!(base.configuration.headings));
    assert_eq!(b["cond"], json!(base.structure.evaluation().cond));
    assert_eq!(b["steps"], json!(base.report.steps));
    assert_eq!(b["directions"], json!(base.sweep.directions));
    assert_eq!(
        b["mean_translation_energy"],
        json!(base.sweep.translation_mean)
    );
}

#[test]
fn a_failed_baseline_bound_and_dynamic_extras_reach_the_energy_check() {
    let mut c = quick_check();
    c.optimal.report.extras = Some(extras(4.0));
    let base = c.baseline.as_mut().unwrap();
    base.report.bound_holds = false;
    base.report.extras = Some(extras(5.0));
    let m = energy_check_json(&c);
    assert_eq!(m["bound_holds"], json!(false));
    assert_eq!(m["electrical_saving_vs_baseline"], json!(1.0 - 4.0 / 5.0));
    for key in dynamic_keys() {
        assert!(m.contains_key(&key), "{key}");
    }
    assert_eq!(m["electrical_energy_j"], json!(4.0));
    c.baseline = None;
    assert_eq!(energy_check_json(&c)["baseline"], Value::Null);
}

#[test]
fn the_dynamic_map_names_every_total() {
    let m = dynamic_json(&extras(3.5));
    let keys: Vec<&str> = m.keys().map(String::as_str).collect();
    assert_eq!(keys[..3], ["model", "electrical_energy_j", "copper_loss_j"]);
    assert_eq!(keys.len(), 14);
    assert_eq!(dynamic_keys(), keys);
    assert_eq!(m["model"], json!("dynamic"));
    assert_eq!(m["electrical_energy_j"], json!(3.5));
    assert_eq!(m["copper_loss_j"], json!(0.25));
    assert_eq!(m["drivetrain_loss_j"], json!(1.5));
    assert_eq!(m["rim_work_j"], json!(0.5));
    assert_eq!(m["slip_loss_j"], json!(0.125));
    assert_eq!(m["rolling_loss_j"], json!(0.0625));
    assert_eq!(m["structure_work_j"], json!(0.3125));
    assert_eq!(m["stored_energy_change_j"], json!(0.03125));
    assert_eq!(m["numerical_loss_j"], json!(0.015625));
    assert_eq!(m["max_current_a"], json!(0.5));
    assert_eq!(m["max_slip_speed"], json!(0.002));
    assert_eq!(m["slip_fraction"], json!(0.25));
    assert_eq!(m["dock_failures"], json!(2));
}

#[test]
fn simulation_and_settings_maps_carry_their_fields() {
    let c = quick_check();
    let mut report = c.optimal.report.clone();
    let m = simulation_json(&report);
    assert_eq!(m["energy"], json!(report.energy));
    assert_eq!(m["steps"], json!(report.steps));
    assert_eq!(m["bound_min_slack"], json!(report.bound_min_slack));
    assert!(!m.contains_key("model"));
    report.extras = Some(extras(1.0));
    assert_eq!(simulation_json(&report)["model"], json!("dynamic"));
    let mut s = c.settings.clone();
    s.initial_offset = [0.01, -0.02, 0.3];
    let m = sim_config_json(&s);
    assert_eq!(
        m["initial_offset"],
        json!({"x": 0.01, "y": -0.02, "psi": 0.3})
    );
    assert_eq!(m["kp"]["x"], json!(s.gains.kp[0]));
    assert_eq!((&m["delay"], &m["seed"]), (&json!(s.delay), &json!(s.seed)));
    assert!(!m.contains_key("model"));
    s.model = PlantModel::dynamic();
    let m = sim_config_json(&s);
    assert_eq!(m["model"], json!("dynamic"));
    assert!(m.contains_key("physics") && m.contains_key("wheel_scaling"));
    let sweep = sweep_json(&c.optimal.sweep);
    let max_deg = c.optimal.sweep.translation_max_direction.to_degrees();
    assert_eq!(
        sweep["worst_case_translation_direction_deg"],
        json!(max_deg)
    );
    assert_eq!(sweep["directions"], json!(c.optimal.sweep.directions));
}

#[test]
fn the_optimization_object_reports_the_solution() {
    let f = families::ring(3).unwrap();
    let evaluation = Evaluation {
        objective: 5.5,
        cond: 1.5,
        sigma_max: 2.0,
        sigma_min: 4.0 / 3.0,
        rank: 3,
        method: Method::Svd,
    };
    let solution = Solution {
        headings: vec![0.5, 1.0, std::f64::consts::FRAC_PI_2],
        evaluation,
        objective: 5.5,
        lower_bound: 5.25,
        sigma_weight: 1.0,
        gap: 0.25,
        dual_certified: true,
        origin: Origin::Dual,
        evaluations: 17,
        polish_iterations: 9,
        elapsed_s: 0.125,
        certificate: None,
        search: crate::optimize::SearchSummary::empty(crate::optimize::Budget::for_modules(3)),
    };
    let options = OptimizeSettings::default();
    let m = optimization_report(&solution, &options);
    assert_eq!(m["sigma_max_squared"], json!(4.0));
    assert_eq!((&m["cond"], &m["rank"]), (&json!(1.5), &json!(3)));
    assert_eq!((&m["lower_bound"], &m["gap"]), (&json!(5.25), &json!(0.25)));
    assert_eq!(m["found_by"], json!("dual"));
    assert_eq!(m["headings_deg"][2], json!(90.0));
    let r = result_formation(&f, &solution, &options);
    assert_eq!(r.headings(), Some(solution.headings.clone()));
    assert_eq!(r.optimization, Some(m));
}

#[test]
fn check_verdicts_at_the_cond_limit_and_on_a_recorded_failed_bound() {
    let f = families::ring(6).unwrap();
    let t = crate::kinematics::tangential_headings(&f.positions());
    let ok = check("r.json", &f, &t, None);
    let cond = ok.evaluation.cond;
    assert!(
        check("r.json", &f, &t, Some(cond)).failure.is_none(),
        "cond = limit passes"
    );
    assert!(check("r.json", &f, &t, Some(cond.next_down()))
        .failure
        .is_some());
    let mut recorded = f.clone();
    recorded.energy_check = Some(object(json!({"bound_holds": false})));
    let bad = check("r.json", &recorded, &t, None);
    assert_eq!(bad.bound_holds, Some(false));
    assert!(bad.failure.unwrap().contains("bound_holds = false"));
    recorded.energy_check = Some(object(json!({"bound_holds": true})));
    assert!(check("r.json", &recorded, &t, None).failure.is_none());
    let row = check_row_json(&ok);
    assert_eq!((&row["n"], &row["rank"]), (&json!(6), &json!(3)));
    assert_eq!(
        (&row["cond"], &row["verdict"]),
        (&json!(cond), &json!("pass"))
    );
    assert_eq!(row["sigma_max"], json!(ok.evaluation.sigma_max));
    let bad = check_row_json(&check("p.json", &f, &[0.0; 6], None));
    assert_eq!(
        (&bad["cond"], &bad["verdict"]),
        (&Value::Null, &json!("fail"))
    );
}
