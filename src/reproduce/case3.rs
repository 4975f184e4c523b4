//! Report section, Case 3 (paper Fig. 7): six lone modules aggregate around a cylinder into the
//! optimized hexagon cage, dock, turn their wheels to the optimized headings and carry the
//! cylinder along a figure-eight ([`crate::aggregate::run`]).

use std::fmt::Write as _;

use serde_json::json;

use super::{step, Context, ErrorRow, ReproduceError, Section, PAYLOADS};
use crate::aggregate::{
    self, plot as aplot, AggregateReport, AggregateSettings, Object, StartSpec,
};
use crate::physics::PhysicsSettings;
use crate::sim::PlantModel;
use crate::trajectory::Trajectory;

/// The paragraph on the same transport under the dynamic model: the object pushed through
/// contacts, the docks' loads from the elastic split, failures counted against the magnets.
fn dynamic_paragraph(
    p: &crate::aggregate::TransportPhysics,
    rms: crate::sim::stats::DofError,
    mass: f64,
) -> String {
    let s = PhysicsSettings::default();
    format!(
        "The same transport under the dynamic model (the cylinder a body of {} kg with ground \
         friction μ = {}, pushed through contacts; approach and reorient kinematic): RMS error \
         {:.3} mm, {:.3} mm, {:.3}°; object {} (largest offset {:.1} mm); electrical energy \
         {:.3} J; {} dock failures against the paper's magnets ({} N tension, {} N·mm bending). \
         The dock loads are the statics of the ring from the wheel, contact and inertial forces \
         on every module, split over its loop as an elastic structure would carry them (docks \
         as springs of {} N/m along and across the face and {} N·m/rad in bending, the \
         bending stiffness that of two magnets {:.0} mm apart).\n\n",
        mass,
        p.object_friction,
        rms.x * 1e3,
        rms.y * 1e3,
        rms.heading.to_degrees(),
        if p.object_escaped {
            "escaped"
        } else {
            "stayed caged"
        },
        p.object_max_offset * 1e3,
        p.electrical_energy,
        p.dock_failures,
        s.dock_tensile_limit,
        s.dock_shear_torque_limit * 1e3,
        s.dock_axial_stiffness,
        s.dock_bending_stiffness,
        2e3 * (s.dock_bending_stiffness / s.dock_axial_stiffness).sqrt(),
    )
}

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
    let dynamic = AggregateSettings {
        model: PlantModel::dynamic(),
        ..settings.clone()
    };
    let d = aggregate::run(hex, &object, &starts, &trajectory, &dynamic)
        .map_err(step("case 3 under the dynamic model"))?
        .report
        .transport;
    let physics = d.physics.as_ref().ok_or_else(|| ReproduceError::Step {
        step: "case 3 under the dynamic model",
        message: "the transport reported no physics".into(),
    })?;
    sec.body.push_str(&dynamic_paragraph(
        physics,
        d.rms_error,
        settings.payload_mass,
    ));
    sec.summary.push((
        "aggregation_dynamic".into(),
        json!({"rms_error": d.rms_error, "dock_failures": physics.dock_failures,
               "object_escaped": physics.object_escaped,
               "electrical_energy_j": physics.electrical_energy,
               "dock_load_model": "elastic split: dock springs at the faces",
               "dock_axial_stiffness": PhysicsSettings::default().dock_axial_stiffness,
               "dock_bending_stiffness": PhysicsSettings::default().dock_bending_stiffness}),
    ));
    Ok(sec)
}
