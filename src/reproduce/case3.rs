//! Report section, Case 3 (paper Fig. 7): six lone modules aggregate around a cylinder into the
//! optimized hexagon cage, dock, turn their wheels to the optimized headings and carry the
//! cylinder along a figure-eight ([`crate::aggregate::run`]).

use std::fmt::Write as _;

use serde_json::json;

use super::{step, Context, ErrorRow, ReproduceError, Section, PAYLOADS};
use crate::aggregate::{
    self, plot as aplot, AggregateReport, AggregateSettings, Object, StartSpec,
};
use crate::trajectory::Trajectory;

/// The section's text from the run's `report` (`modules` lone modules around `object`).
fn body(report: &AggregateReport, modules: usize, object: &Object) -> String {
    let (r, t) = (report, &report.transport);
    let mut stages = String::new();
    for s in &r.stages {
        let _ = write!(stages, "{} {:.1}–{:.1} s; ", s.name, s.start, s.end);
    }
    format!(
        "{} lone modules from seeded random starts; the object is {} \
         (caged: {}, clearance to the modules {:.1} mm, largest gap between neighbours {}). \
         Slots by the Hungarian method on travel distance ({:.3} m in all); modules dock one at a \
         time, each onto one already in place, the last {:.0} cm along the docking face normal; \
         then every wheel turns on the spot to its optimized heading (base motion {:.1e} m) and \
         the structure carries {} kg along the figure-eight. Stages: {}\
         minimum clearance between bodies not docked to each other: {:.2} mm (at t = {:.1} s, {} / {}); \
         overlap-free: {}. Transport RMS error {:.3} mm, {:.3} mm, {:.3}°, energy {:.2} rad²/s.\n\n\
         ![paths](case3-paths.png)\n\nEvery module's position and wheel heading over time (paper \
         Fig. 7b):\n\n![states](case3-states.png)\n\n![animation](case3.gif)\n\n",
        modules,
        object.spec(),
        r.caged,
        r.cage.clearance * 1e3,
        r.cage.escape_gap.map_or("—".to_string(), |g| format!("{:.1} mm", g * 1e3)),
        r.assignment_distance,
        aggregate::FINAL_APPROACH * 100.0,
        r.reorient_base_motion,
        t.payload_mass,
        stages,
        r.min_clearance_undocked.clearance * 1e3,
        r.min_clearance_undocked.t,
        r.min_clearance_undocked.between[0],
        r.min_clearance_undocked.between[1],
        r.overlap_free,
        t.rms_error[0] * 1e3,
        t.rms_error[1] * 1e3,
        t.rms_error[2].to_degrees(),
        t.energy,
    )
}

/// Runs the section on the optimized hexagon cage.
pub(super) fn section(ctx: &mut Context) -> Result<Section, ReproduceError> {
    let mut sec =
        Section::new("Case 3: six modules aggregate around a cylinder and carry it (paper Fig. 7)");
    let hex = &ctx.hexagon()?.formation;
    let object = Object::parse("cylinder:radius=0.045").map_err(step("case 3 object"))?;
    let trajectory = Trajectory::parse("figure8").map_err(step("trajectory"))?;
    let start = StartSpec::parse(&format!("random:seed={}", ctx.settings.seed % 1000))
        .map_err(step("case 3 start"))?;
    let starts =
        aggregate::resolve_start(&start, hex, &trajectory).map_err(step("case 3 start"))?;
    let settings = AggregateSettings {
        transport_duration: Some(ctx.duration(trajectory.default_duration())),
        payload_mass: PAYLOADS[0],
        ..AggregateSettings::default()
    };
    let outcome =
        aggregate::run(hex, &object, &starts, &trajectory, &settings).map_err(step("case 3"))?;
    let r = &outcome.report;
    let paths = sec.figure(&ctx.settings.out, "case3-paths.png");
    aplot::paths_grid(&outcome, &trajectory)
        .save(&paths)
        .map_err(step("case 3 figure"))?;
    let states = sec.figure(&ctx.settings.out, "case3-states.png");
    aplot::states_grid(&outcome)
        .save(&states)
        .map_err(step("case 3 figure"))?;
    let gif = sec.figure(&ctx.settings.out, "case3.gif");
    let frames = if ctx.settings.quick { 40 } else { 120 };
    aplot::animate(&outcome, &gif, frames, (480, 480), 80).map_err(step("case 3 animation"))?;
    let t = &r.transport;
    sec.summary.push((
        "aggregation".into(),
        json!({"caged": r.caged, "min_clearance_undocked": r.min_clearance_undocked.clearance,
               "overlap_free": r.overlap_free, "stages": r.stages,
               "transport_rms_error": t.rms_error}),
    ));
    sec.errors.push(ErrorRow {
        case: format!(
            "Case 3: hexagon cage carrying the cylinder ({} kg), figure8",
            settings.payload_mass
        ),
        rms: t.rms_error,
        max: t.max_error,
        energy: Some(t.energy),
    });
    sec.body = body(r, starts.len(), &object);
    Ok(sec)
}
