//! Report section: the hexagon cage's optimized headings against the alternative heading
//! configurations on one transport task (paper Fig. 4): energy, tracking and the energy sweep of
//! each, and whether the optimized one uses the least energy on this path.

use crate::math;
use std::fmt::Write as _;

use serde_json::json;

use super::{step, Context, ReproduceError, Section};
use crate::plot;
use crate::sim::compare::{self, Configuration, ConfigurationRow, Skipped};
use crate::sim::SimSettings;
use crate::trajectory::Trajectory;

/// The table: one row per configuration that ran, then one per skipped configuration.
fn table(sec: &mut Section, duration: f64, rows: &[ConfigurationRow], skipped: &[Skipped]) {
    let _ = writeln!(
        sec.body,
        "The hexagon cage on the figure-eight ({duration:.0} s, 20 ms delay, saturation on). energy = \
         Σ Σω² Δt (rad²/s); worst_tr = max over directions of Σω² at unit speed, per (m/s)²; rot = Σω² at unit rotation rate.\n\n\
         | configuration | cond | σmax² | energy | RMS xy (mm) | worst_tr | mean_tr | rot |\n|---|---|---|---|---|---|---|---|"
    );
    for r in rows {
        let (name, rep, sweep) = (&r.configuration.name, &r.report, &r.sweep);
        let cond = r.structure.evaluation().cond;
        let sigma2 = r.structure.sigma_max_sq();
        let rms_xy = math::hypot(rep.rms_error[0], rep.rms_error[1]) * 1e3;
        let _ = writeln!(
            sec.body,
            "| {name} | {cond:.3} | {sigma2:.1} | {:.2} | {rms_xy:.3} | {:.1} | {:.1} | {:.2} |",
            rep.energy, sweep.translation_max_exact, sweep.translation_mean, sweep.rotation
        );
    }
    for s in skipped {
        let _ = writeln!(
            sec.body,
            "| {} | skipped: {} | | | | | | |",
            s.configuration.name, s.reason
        );
    }
}

/// The finding: which configuration used the least energy (`rows` are sorted by energy), against
/// the optimized one `opt`, and what the optimum guarantees instead.
fn finding(sec: &mut Section, rows: &[ConfigurationRow], opt: &ConfigurationRow) {
    let least = &rows[0];
    let _ = writeln!(
        sec.body,
        "\n![comparison](compare.png)\n\n**Finding.** Least energy on this path: **{}** ({:.2} vs {:.2} \
         for the optimized headings, {:+.2} %). The paper reports that the optimized configuration \
         uses the least energy; here {}. What the optimum guarantees is the worst case: no \
         configuration has a lower worst-case translation energy ({:.1} per (m/s)², the floor \
         n/(2R²)), while the mean over directions is the same n/(2R²) for every configuration, so \
         on a path that visits all directions the energies differ only through rotation and the \
         path's direction bias.\n",
        least.configuration.name,
        least.report.energy,
        opt.report.energy,
        100.0 * (opt.report.energy / least.report.energy - 1.0),
        if least.configuration.name == "optimized" {
            "we agree".to_string()
        } else {
            "we do not reproduce that claim on this path".to_string()
        },
        opt.sweep.translation_max_exact,
    );
    sec.summary.push((
        "comparison".into(),
        json!({"least_energy": least.configuration.name,
               "energies": rows.iter().map(|r| json!({"configuration": r.configuration.name, "energy": r.report.energy})).collect::<Vec<_>>()}),
    ));
}

/// The configurations of Fig. 4 on the hexagon cage: optimized first, then the alternatives.
pub(super) fn configurations(ctx: &Context) -> Result<Vec<Configuration>, ReproduceError> {
    let hex = ctx.hexagon()?;
    let mut configs = vec![Configuration {
        name: "optimized".into(),
        headings: hex.solution.headings.clone(),
    }];
    configs.extend(compare::alternatives(
        &hex.formation.positions(),
        ctx.settings.seed,
    ));
    Ok(configs)
}

/// Runs the section on the optimized hexagon cage.
pub(super) fn section(ctx: &mut Context) -> Result<Section, ReproduceError> {
    let mut sec = Section::new("Heading configurations on one transport task (paper Fig. 4)");
    let hex = ctx.hexagon()?;
    let fig8 = Trajectory::parse("figure8").map_err(step("trajectory"))?;
    let cfg = SimSettings {
        duration: ctx.duration(fig8.default_duration()),
        ..ctx.base.clone()
    };
    let positions = hex.formation.positions();
    let configs = configurations(ctx)?;
    let (rows, skipped) = compare::compare(
        &positions,
        hex.formation.wheel_radius,
        Some(&crate::sim::StructureBody::of(&hex.formation)),
        configs,
        &fig8,
        &cfg,
    )
    .map_err(step("configuration comparison"))?;
    let fig = sec.figure(&ctx.settings.out, "compare.png");
    plot::simulation::comparison_grid(
        "hexagon cage on figure8: heading configurations",
        &rows,
        cfg.dt,
    )
    .save(&fig)
    .map_err(step("comparison figure"))?;
    table(&mut sec, cfg.duration, &rows, &skipped);
    let opt = rows
        .iter()
        .find(|r| r.configuration.name == "optimized")
        .ok_or_else(|| ReproduceError::Step {
            step: "configuration comparison",
            message: "the optimized headings did not run".into(),
        })?;
    finding(&mut sec, &rows, opt);
    Ok(sec)
}
