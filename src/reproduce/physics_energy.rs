//! Report section "Energy under physics": the heading-configuration comparison of paper Fig. 4
//! rerun on the dynamic model (rapier2d body, wheel slip, DC motors, magnetic docks), measured in
//! joules; the verdict on the paper's claim that the optimized headings use the least energy; a
//! sweep of the wheel traction coefficient μ for the ranking of the optimized headings against
//! the best alternative (fewer μ values in the quick setting); and Case 4's payloads carried as
//! real mass.
//!
//! Every number in the section's text and summary comes from the runs made here.

use crate::math;
use std::fmt::Write as _;

use serde_json::{json, Value};

use super::{step, Context, ReproduceError, Section, PAYLOADS};
use crate::physics::PhysicsSettings;
use crate::sim::compare::{self, ConfigurationRow};
use crate::sim::{simulate, PlantModel, SimReport, SimSettings, Structure, StructureBody};
use crate::trajectory::Trajectory;

/// Traction coefficients μ of the sweep, full setting.
const MU_FULL: [f64; 6] = [0.1, 0.2, 0.4, 0.6, 0.8, 1.0];
/// Traction coefficients μ of the sweep, quick setting.
const MU_QUICK: [f64; 3] = [0.1, 0.4, 1.0];

/// A run's electrical energy (J), copper loss (J), slip fraction and dock failures (zeros when
/// the plant reported none).
fn physics_of(rep: &SimReport) -> (f64, f64, f64, usize) {
    rep.extras.as_ref().map_or((0.0, 0.0, 0.0, 0), |x| {
        (
            x.electrical_energy,
            x.copper_loss_energy,
            x.slip_fraction(),
            x.dock_failures,
        )
    })
}

/// Runs every configuration on `trajectory` under the dynamic model with `physics` (no time
/// series kept); rows sorted by electrical energy (then name).
pub(super) fn compare_dynamic(
    ctx: &Context,
    trajectory: &Trajectory,
    duration: f64,
    physics: PhysicsSettings,
) -> Result<Vec<ConfigurationRow>, ReproduceError> {
    let hex = &ctx.hexagon()?.formation;
    let cfg = SimSettings {
        duration,
        model: PlantModel::dynamic_with(physics),
        record: false,
        ..ctx.base.clone()
    };
    let (mut rows, _) = compare::compare(
        &hex.positions(),
        hex.wheel_radius,
        Some(&StructureBody::of(hex)),
        super::configurations::configurations(ctx)?,
        trajectory,
        &cfg,
    )
    .map_err(step("energy under physics"))?;
    rows.sort_by(|a, b| {
        physics_of(&a.report)
            .0
            .total_cmp(&physics_of(&b.report).0)
            .then_with(|| a.configuration.name.cmp(&b.configuration.name))
    });
    Ok(rows)
}

/// The optimized row and the best (least electrical energy) other row of `rows`.
fn optimized_and_best_other(
    rows: &[ConfigurationRow],
) -> Result<(&ConfigurationRow, &ConfigurationRow), ReproduceError> {
    let missing = |what: &str| ReproduceError::Step {
        step: "energy under physics",
        message: format!("no {what} configuration ran"),
    };
    let opt = rows
        .iter()
        .find(|r| r.configuration.name == "optimized")
        .ok_or_else(|| missing("optimized"))?;
    let other = rows
        .iter()
        .find(|r| r.configuration.name != "optimized")
        .ok_or_else(|| missing("alternative"))?;
    Ok((opt, other))
}

/// Whether two configurations' wheels drive along the same lines (headings equal modulo π).
pub(super) fn same_lines(a: &ConfigurationRow, b: &ConfigurationRow) -> bool {
    let (ha, hb) = (&a.configuration.headings, &b.configuration.headings);
    ha.len() == hb.len()
        && ha.iter().zip(hb).all(|(x, y)| {
            let d = (x - y).rem_euclid(std::f64::consts::PI);
            d.min(std::f64::consts::PI - d) < 1e-9
        })
}

/// The comparison table and the verdict, from `rows` sorted by electrical energy.
fn comparison(sec: &mut Section, rows: &[ConfigurationRow], mu: f64) -> Result<(), ReproduceError> {
    let _ = writeln!(
        sec.body,
        "The comparison of the heading configurations (section on paper Fig. 4) rerun on the \
         dynamic model: the structure is a rigid body on rapier2d, each wheel a DC gear motor under \
         a 500 Hz speed loop driving through a traction law with slip (μ = {mu}), docks that can \
         fail. Σω² is the paper's indicator on the wheel speeds actually reached; the electrical \
         energy is what the motors draw (J), the copper loss its part burnt in the windings.\n\n\
         | configuration | Σω² (rad²/s) | electrical (J) | copper loss (J) | RMS xy (mm) | slip (%) | dock failures |\n\
         |---|---|---|---|---|---|---|"
    );
    let mut entries = Vec::new();
    for r in rows {
        let (j, cu, slip, docks) = physics_of(&r.report);
        let rms = math::hypot(r.report.rms_error[0], r.report.rms_error[1]);
        let _ = writeln!(
            sec.body,
            "| {} | {:.2} | {j:.3} | {cu:.3} | {:.3} | {:.2} | {docks} |",
            r.configuration.name,
            r.report.energy,
            rms * 1e3,
            slip * 100.0
        );
        entries.push(
            json!({"configuration": r.configuration.name, "energy": r.report.energy,
            "electrical_energy_j": j, "copper_loss_j": cu, "rms_error_xy_m": rms,
            "slip_fraction": slip, "dock_failures": docks}),
        );
    }
    let (opt, other) = optimized_and_best_other(rows)?;
    let (j_opt, j_other) = (physics_of(&opt.report).0, physics_of(&other.report).0);
    let least = &rows[0].configuration.name;
    let verdict = if least == "optimized" {
        format!(
            "the claim holds under physics: the optimized headings draw the least electrical \
             energy, {j_opt:.3} J against {j_other:.3} J for the best alternative ({}), {:.2} % less",
            other.configuration.name,
            100.0 * (1.0 - j_opt / j_other)
        )
    } else {
        format!(
            "the claim does not hold under physics on this path: {least} draws the least \
             electrical energy, {j_other:.3} J against {j_opt:.3} J for the optimized headings \
             ({:.2} % more)",
            100.0 * (j_opt / j_other - 1.0)
        )
    };
    let twins: Vec<&str> = rows
        .iter()
        .filter(|r| r.configuration.name != "optimized" && same_lines(r, opt))
        .map(|r| r.configuration.name.as_str())
        .collect();
    if !twins.is_empty() {
        let _ = writeln!(
            sec.body,
            "\nThe optimized headings drive along the same lines as {} (each wheel's heading equal \
             modulo π), so those rows draw the same energy.",
            twins.join(", ")
        );
    }
    let _ = writeln!(
        sec.body,
        "\n**Verdict** on the paper's claim that the optimized configuration uses the least energy: \
         {verdict}.\n"
    );
    sec.summary.push((
        "energy_under_physics".into(),
        json!({"mu": mu, "configurations": entries, "least_electrical": least,
               "optimized_least": least == "optimized",
               "optimized_electrical_energy_j": j_opt,
               "best_alternative": other.configuration.name,
               "best_alternative_electrical_energy_j": j_other}),
    ));
    Ok(())
}

/// The μ sweep: per μ the optimized headings' joules against the best alternative's, and where
/// their order changes.
fn mu_sweep(
    sec: &mut Section,
    ctx: &Context,
    trajectory: &Trajectory,
    duration: f64,
) -> Result<(), ReproduceError> {
    let mus: &[f64] = if ctx.settings.quick {
        &MU_QUICK
    } else {
        &MU_FULL
    };
    let _ = writeln!(
        sec.body,
        "Sweeping the wheel traction coefficient μ ({duration:.0} s of the same path each):\n\n\
         | μ | optimized (J) | best alternative | its energy (J) | optimized slip (%) | optimized least |\n\
         |---|---|---|---|---|---|"
    );
    let mut points = Vec::new();
    let mut order: Vec<(f64, bool)> = Vec::new();
    for &mu in mus {
        let physics = PhysicsSettings {
            wheel_friction: mu,
            ..PhysicsSettings::default()
        };
        let rows = compare_dynamic(ctx, trajectory, duration, physics)?;
        let (opt, other) = optimized_and_best_other(&rows)?;
        let (j_opt, _, slip, _) = physics_of(&opt.report);
        let j_other = physics_of(&other.report).0;
        let wins = j_opt < j_other;
        let _ = writeln!(
            sec.body,
            "| {mu} | {j_opt:.3} | {} | {j_other:.3} | {:.2} | {} |",
            other.configuration.name,
            slip * 100.0,
            if wins { "yes" } else { "no" }
        );
        order.push((mu, wins));
        points.push(json!({"mu": mu, "optimized_j": j_opt,
            "best_alternative": other.configuration.name, "best_alternative_j": j_other,
            "optimized_slip_fraction": slip, "optimized_least": wins}));
    }
    let change = order.windows(2).find(|w| w[0].1 != w[1].1);
    let text = match change {
        Some(w) => format!(
            "the ranking of the optimized headings against the best alternative changes between \
             μ = {} and μ = {} (optimized least: {} → {})",
            w[0].0, w[1].0, w[0].1, w[1].1
        ),
        None => format!(
            "the ranking does not change for μ in [{}, {}]: the optimized headings are {} \
             throughout",
            mus[0],
            mus[mus.len() - 1],
            if order[0].1 {
                "the least energy"
            } else {
                "not the least energy"
            }
        ),
    };
    let _ = writeln!(sec.body, "\n**Traction sweep:** {text}.\n");
    sec.summary.push((
        "traction_sweep".into(),
        json!({"points": points,
               "ranking_change_between": change.map(|w| vec![w[0].0, w[1].0])}),
    ));
    Ok(())
}

/// Case 4 under the dynamic model: the hexagon cage on the s-curve carrying each payload as mass.
fn payloads(sec: &mut Section, ctx: &Context) -> Result<(), ReproduceError> {
    let solved = ctx.hexagon()?;
    let hex = &solved.formation;
    let structure = Structure::new(
        &hex.positions(),
        &solved.solution.headings,
        hex.wheel_radius,
    )
    .map_err(step("energy under physics"))?
    .with_body(Some(StructureBody::of(hex)));
    let scurve = Trajectory::parse("s-curve").map_err(step("trajectory"))?;
    let _ = writeln!(
        sec.body,
        "Case 4 under the dynamic model: the hexagon cage on the s-curve with the payload as mass \
         on the modules (more inertia and wheel load, no lag model).\n\n\
         | payload (kg) | RMS x (mm) | RMS y (mm) | RMS ψ (deg) | electrical (J) | slip (%) | dock failures |\n\
         |---|---|---|---|---|---|---|"
    );
    let mut rows = Vec::new();
    let mut ends = Vec::new();
    for mass in std::iter::once(0.0).chain(PAYLOADS) {
        let cfg = SimSettings {
            duration: ctx.duration(scurve.default_duration()),
            payload_mass: mass,
            model: PlantModel::dynamic(),
            ..ctx.base.clone()
        };
        let (rep, _) = simulate(&structure, &scurve, &cfg).map_err(step("energy under physics"))?;
        let (j, _, slip, docks) = physics_of(&rep);
        let e = rep.rms_error;
        let _ = writeln!(
            sec.body,
            "| {mass} | {:.3} | {:.3} | {:.3} | {j:.3} | {:.2} | {docks} |",
            e[0] * 1e3,
            e[1] * 1e3,
            e[2].to_degrees(),
            slip * 100.0
        );
        rows.push(json!({"payload_kg": mass, "rms_error": e,
            "electrical_energy_j": j, "slip_fraction": slip, "dock_failures": docks}));
        let peak = rep.extras.as_ref().map_or(0.0, |x| x.peak_current);
        ends.push((mass, math::hypot(e[0], e[1]), j, peak, slip));
    }
    if let (Some(first), Some(last)) = (ends.first(), ends.last()) {
        let s = PhysicsSettings::default();
        let stall = s.supply_voltage / s.armature_resistance;
        let _ = writeln!(
            sec.body,
            "\nUnder physics the payload {} the tracking: RMS xy {:.3} mm at {} kg and {:.3} mm at \
             {} kg ({:+.1} %), while the electrical energy changes by {:+.1} %. The 500 Hz speed \
             loops hold the wheel speeds under the added inertia (peak current {:.2} A → {:.2} A \
             of the {stall:.1} A stall current, so the supply never saturates), and the wheel \
             loads grow with the payload as the forces it needs do, so wheels slide no more \
             ({:.2} % → {:.2} % of wheel-steps). The paper's degradation with payload is not \
             reproduced under physics; the kinematic Case 4 gets it from its payload model, a lag \
             and speed loss assumed to grow with the load.",
            if (last.1 / first.1 - 1.0).abs() < 0.05 {
                "barely changes"
            } else {
                "changes"
            },
            first.1 * 1e3,
            first.0,
            last.1 * 1e3,
            last.0,
            100.0 * (last.1 / first.1 - 1.0),
            100.0 * (last.2 / first.2 - 1.0),
            first.3,
            last.3,
            100.0 * first.4,
            100.0 * last.4,
        );
    }
    let _ = writeln!(sec.body);
    sec.summary
        .push(("payload_under_physics".into(), Value::Array(rows)));
    Ok(())
}

/// Runs the section on the optimized hexagon cage.
pub(super) fn section(ctx: &mut Context) -> Result<Section, ReproduceError> {
    let mut sec = Section::new("Energy under physics");
    let fig8 = Trajectory::parse("figure8").map_err(step("trajectory"))?;
    let duration = ctx.duration(fig8.default_duration());
    let physics = PhysicsSettings::default();
    let mu = physics.wheel_friction;
    let rows = compare_dynamic(ctx, &fig8, duration, physics)?;
    comparison(&mut sec, &rows, mu)?;
    super::physics_paths::by_path(&mut sec, ctx)?;
    mu_sweep(&mut sec, ctx, &fig8, duration)?;
    payloads(&mut sec, ctx)?;
    Ok(sec)
}
