//! Unit tests of the aggregation pipeline: caging, clearances, docking geometry, headings,
//! payload and errors.

use super::*;
use crate::trajectory::wrap_angle;

fn hexagon() -> Formation {
    let p = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("formations/hexagon-cage.json");
    Formation::from_path(&p).unwrap()
}

fn short(payload: f64) -> AggregateSettings {
    AggregateSettings {
        payload_mass: payload,
        transport_duration: Some(3.0),
        ..AggregateSettings::default()
    }
}

/// `n` (None: one per slot) seeded random starts around `f` placed for `tr`.
fn random(f: &Formation, tr: &Trajectory, seed: u64, n: Option<usize>) -> Vec<StartPose> {
    resolve_start(&StartSpec::Random { seed, n }, f, tr).unwrap()
}

/// Aggregates the hexagon cage around a cylinder of `radius` (m), from the seeded random starts
/// `seed` (one module per slot), then transports along `trajectory` with `settings`.
fn hexagon_run(trajectory: &str, seed: u64, radius: f64, settings: &AggregateSettings) -> Outcome {
    let f = hexagon();
    let tr = Trajectory::parse(trajectory).unwrap();
    let starts = random(&f, &tr, seed, None);
    run(&f, &Object::Cylinder { radius }, &starts, &tr, settings).unwrap()
}

#[test]
fn hexagon_cages_a_cylinder_up_to_its_inner_clearance_and_no_larger() {
    let f = hexagon();
    let inner = check_cage(&f, &Object::Cylinder { radius: 0.01 }).inner_clearance_radius;
    // Centres 0.1 m from the middle, module radius 0.05 m.
    assert!((inner - 0.05).abs() < 1e-12, "{inner}");
    for r in [1e-4, 0.02, 0.04, inner] {
        let c = check_cage(&f, &Object::Cylinder { radius: r });
        assert!(c.caged && c.fits && c.reason.is_none(), "{r}: {c:?}");
        assert!((c.clearance - (inner - r)).abs() < 1e-12);
        assert_eq!(c.escape_gap, Some(0.0), "docked ring: no gap");
    }
    for r in [inner + 1e-6, 0.06, 0.2] {
        let c = check_cage(&f, &Object::Cylinder { radius: r });
        assert!(!c.caged && !c.fits, "{r}: {c:?}");
        assert!(c.reason.unwrap().contains("does not fit"));
    }
    // A square turns freely inside: its corners must clear, its sides cannot slip out.
    let sq = Object::parse("polygon:0.03,0.03,-0.03,0.03,-0.03,-0.03,0.03,-0.03").unwrap();
    assert!(check_cage(&f, &sq).caged);
    let big = Object::parse("polygon:0.04,0.04,-0.04,0.04,-0.04,-0.04,0.04,-0.04").unwrap();
    assert!(
        !check_cage(&f, &big).caged,
        "corners reach 0.0566 m > 0.05 m"
    );
}

/// Minimum clearance recomputed from the timeline alone (independent of the run's meter).
fn timeline_clearance(tl: &Timeline) -> f64 {
    let d = tl.diameter;
    let mut min = f64::INFINITY;
    for f in &tl.frames {
        for i in 0..f.poses.len() {
            for j in i + 1..f.poses.len() {
                let (a, b) = (f.poses[i], f.poses[j]);
                min = min.min((a[0] - b[0]).hypot(a[1] - b[1]) - d);
            }
            let c = tl
                .object
                .signed_distance([f.poses[i][0], f.poses[i][1]], f.object)
                - 0.5 * d;
            min = min.min(c);
        }
    }
    min
}

#[test]
fn seeded_random_starts_aggregate_without_overlap() {
    let f = hexagon();
    let object = Object::Cylinder { radius: 0.045 };
    let tr = Trajectory::parse("circle").unwrap();
    for seed in 1..=6u64 {
        let n = 6 + (seed as usize % 3);
        let starts = random(&f, &tr, seed, Some(n));
        let out = run(&f, &object, &starts, &tr, &short(0.3)).unwrap();
        let r = &out.report;
        assert!(r.overlap_free && r.caged, "seed {seed}: {r:?}");
        // Undocked bodies never touch; docked contacts and the cage are the only zeros.
        assert!(
            r.min_clearance_undocked.clearance > 0.0,
            "seed {seed}: {:?}",
            r.min_clearance_undocked
        );
        let independent = timeline_clearance(&out.timeline);
        assert!(
            independent >= -OVERLAP_TOLERANCE,
            "seed {seed}: {independent}"
        );
        assert!((independent - r.min_clearance).abs() < 1e-12);
        // Stages follow each other; the bases stand still while the wheels turn.
        assert_eq!(r.stages.len(), 3);
        assert!(r.stages.windows(2).all(|w| w[0].end == w[1].start));
        assert_eq!(r.reorient_base_motion, 0.0);
        assert_eq!(r.docking.len(), 6);
        // Each module docks to one already in place (the formation's docks), the first to none.
        let mut placed: Vec<&str> = Vec::new();
        for (k, e) in r.docking.iter().enumerate() {
            assert_eq!(e.docked_to.is_empty(), k == 0, "{e:?}");
            assert!(e.docked_to.iter().all(|s| placed.contains(&s.as_str())));
            let slot = f.modules.iter().position(|m| m.id == e.slot).unwrap();
            for s in &e.docked_to {
                let j = f.modules.iter().position(|m| &m.id == s).unwrap();
                assert!(f.docks.contains(&(slot.min(j), slot.max(j))));
            }
            assert!(e.snap_distance <= DOCK_ALIGN_RANGE);
            placed.push(&e.slot);
        }
        // Idle modules (n > 6) never move.
        let first = &out.timeline.frames[0];
        let last = out.timeline.frames.last().unwrap();
        for (i, s) in out.timeline.slots.iter().enumerate() {
            if s.is_none() {
                assert_eq!(first.poses[i], last.poses[i]);
            }
        }
    }
}

#[test]
fn the_final_approach_runs_along_the_docking_face_normal() {
    let f = hexagon();
    let out = hexagon_run("line", 3, 0.03, &short(0.0));
    let slots = slot_positions(&f, object_start(&Trajectory::parse("line").unwrap()));
    let id = |s: &str| f.modules.iter().position(|m| m.id == s).unwrap();
    for e in &out.report.docking {
        let g = slots[id(&e.slot)];
        if !e.docked_to.is_empty() {
            // Travel direction: the sum of the unit vectors from the slot to its partners.
            let sum = e.docked_to.iter().fold([0.0, 0.0], |a, s| {
                let p = slots[id(s)];
                let l = (p[0] - g[0]).hypot(p[1] - g[1]);
                [a[0] + (p[0] - g[0]) / l, a[1] + (p[1] - g[1]) / l]
            });
            let want = sum[1].atan2(sum[0]);
            assert!(wrap_angle(want - e.approach_heading).abs() < 1e-9, "{e:?}");
        }
        // Every position of the final approach lies on the line through the slot (1 mm).
        let m = out
            .timeline
            .ids
            .iter()
            .position(|i| i == &e.module)
            .unwrap();
        let (s, c) = e.approach_heading.sin_cos();
        let dock_frames: Vec<&Frame> = out
            .timeline
            .frames
            .iter()
            .filter(|fr| fr.moving == Some(m) && fr.phase == Phase::Dock)
            .collect();
        assert!(dock_frames.len() > 100, "{}", dock_frames.len());
        for fr in dock_frames {
            let p = fr.poses[m];
            let lateral = -s * (p[0] - g[0]) + c * (p[1] - g[1]);
            assert!(lateral.abs() < 1e-3, "{e:?}: {lateral}");
        }
    }
}

#[test]
fn wheels_end_at_the_optimized_headings_and_transport_tracks() {
    let f = hexagon();
    let out = hexagon_run("s-curve", 9, 0.05, &short(0.3));
    let r = &out.report;
    let opt = crate::optimize::optimize(
        &crate::Objective::new(&f.positions(), f.wheel_radius),
        &crate::optimize::OptimizeSettings::default(),
    );
    assert!(
        (r.objective - opt.objective).abs() < 1e-6,
        "{} {}",
        r.objective,
        opt.objective
    );
    for (h, o) in r.headings.iter().zip(&opt.headings) {
        // The same wheel axis: equal modulo π.
        let d = (h - o).rem_euclid(std::f64::consts::PI);
        assert!(d.min(std::f64::consts::PI - d) < 1e-9, "{h} {o}");
    }
    // The structure starts on its reference: errors stay at the delay level (mm).
    assert!(
        r.transport.max_error[0] < 2e-3 && r.transport.max_error[1] < 2e-3,
        "{:?}",
        r.transport
    );
    assert!(r.reorient_residual < 0.05);
}

#[test]
fn payload_of_1_2_kg_tracks_worse_than_0_3_kg() {
    let go = |kg: f64| {
        let o = AggregateSettings {
            payload_mass: kg,
            ..AggregateSettings::default()
        };
        hexagon_run("figure8", 2, 0.04, &o).report.transport
    };
    let (light, heavy) = (go(0.3), go(1.2));
    let worst = |t: &TransportReport| t.rms_error[0].hypot(t.rms_error[1]);
    assert!(worst(&heavy) > 1.2 * worst(&light), "{light:?} {heavy:?}");
    assert!(
        heavy.max_error[0].max(heavy.max_error[1]) > light.max_error[0].max(light.max_error[1])
    );
}

#[test]
fn bad_setups_are_errors_that_say_why() {
    let f = hexagon();
    let tr = Trajectory::parse("line").unwrap();
    let fail = |radius: f64, starts: &[StartPose], settings: &AggregateSettings| {
        run(&f, &Object::Cylinder { radius }, starts, &tr, settings).unwrap_err()
    };
    let e = fail(0.04, &random(&f, &tr, 1, Some(4)), &short(0.3));
    assert!(
        matches!(
            e,
            AggregateError::TooFewModules {
                modules: 4,
                slots: 6
            }
        ),
        "{e}"
    );
    let starts = random(&f, &tr, 1, None);
    let e = fail(0.07, &starts, &short(0.3));
    assert!(
        e.to_string().contains("does not cage") && e.to_string().contains("does not fit"),
        "{e}"
    );
    let mut bad = starts.clone();
    bad[1].pose = [bad[0].pose[0] + 0.05, bad[0].pose[1], 0.0];
    let e = fail(0.04, &bad, &short(0.3));
    assert!(matches!(e, AggregateError::StartOverlap { .. }), "{e}");
    let zero_dt = AggregateSettings {
        dt: 0.0,
        ..short(0.3)
    };
    let e = fail(0.04, &starts, &zero_dt);
    assert!(
        matches!(e, AggregateError::Config { field: "dt", .. }),
        "{e}"
    );
}

#[test]
fn stages_serialize_to_their_names_and_phases_belong_to_stages() {
    let names: Vec<serde_json::Value> = Stage::ALL
        .iter()
        .map(|s| serde_json::to_value(s).unwrap())
        .collect();
    assert_eq!(names, ["approach", "reorient", "transport"]);
    for s in Stage::ALL {
        assert_eq!(s.to_string(), s.name());
    }
    let phases = [
        Phase::Approach,
        Phase::Dock,
        Phase::Reorient,
        Phase::Transport,
    ];
    let stages: Vec<Stage> = phases.iter().map(|p| p.stage()).collect();
    assert_eq!(
        stages,
        [
            Stage::Approach,
            Stage::Approach,
            Stage::Reorient,
            Stage::Transport
        ]
    );
    for p in phases {
        assert_eq!(serde_json::to_value(p).unwrap(), p.name());
    }
}

#[test]
fn the_report_lists_the_stages_in_enum_order_and_frames_follow_it() {
    let out = hexagon_run("circle", 7, 0.04, &short(0.3));
    let r = &out.report;
    let order: Vec<Stage> = r.stages.iter().map(|s| s.name).collect();
    assert_eq!(order, Stage::ALL);
    assert_eq!(r.stages[0].start, 0.0);
    assert_eq!(r.duration, r.stages[2].end);
    for s in Stage::ALL {
        let span = r.span(s).unwrap();
        assert!(span.end > span.start, "{s}: {span:?}");
        assert_eq!(r.stage_duration(s), span.end - span.start);
    }
    // Every frame lies in its stage's span, and the stages never go back.
    let rank = |s: Stage| Stage::ALL.iter().position(|&x| x == s).unwrap();
    let mut last = 0;
    for fr in &out.timeline.frames {
        let s = fr.phase.stage();
        assert!(rank(s) >= last, "t = {}: {s} after a later stage", fr.t);
        last = rank(s);
        let span = r.span(s).unwrap();
        assert!(
            fr.t >= span.start - 1e-9 && fr.t <= span.end + 1e-9,
            "{fr:?}"
        );
    }
    assert_eq!(
        out.timeline.frames.len(),
        r.steps + 2,
        "t = 0, then one per step"
    );
}

/// Three lone modules near the start of `tr`: a and b 0.13 m apart (a 3 cm gap), c far away.
fn three_modules(tr: &Trajectory) -> Vec<StartPose> {
    let p = object_start(tr);
    let at = |id: &str, dx: f64, dy: f64| StartPose {
        id: id.into(),
        pose: [p[0] + dx, p[1] + dy, 0.0],
    };
    vec![at("a", 0.3, 0.0), at("b", 0.3, 0.13), at("c", -0.4, 0.0)]
}

#[test]
fn recording_a_frame_measures_every_clearance_of_that_instant() {
    let f = hexagon();
    let tr = Trajectory::parse("line").unwrap();
    let (starts, p) = (three_modules(&tr), object_start(&tr));
    let (object, settings) = (
        Object::Cylinder { radius: 0.045 },
        AggregateSettings::default(),
    );
    let mut world = World::new(&f, &object, &starts, &tr, &settings);
    assert!(world.frames.is_empty());
    world.record(Phase::Approach, None);
    assert_eq!(world.frames.len(), 1);
    assert_eq!(world.frames[0].poses, world.poses);
    assert_eq!(world.frames[0].object, p);
    let c = &world.clearance;
    assert!((c.min_all - 0.03).abs() < 1e-12, "{}", c.min_all);
    assert!((c.min_undocked.clearance - 0.03).abs() < 1e-12);
    assert_eq!(c.min_undocked.between, ["a".to_string(), "b".to_string()]);
    // b comes within 0.5 mm of a, then docks onto a: the magnets close the gap, and the contact
    // no longer counts against the undocked clearance.
    let a = world.poses[0];
    world.t = 1.0;
    world.poses[1] = [a[0], a[1] + 0.1005, 0.0];
    world.record(Phase::Dock, Some(1));
    world.dock(1, [a[0], a[1] + 0.1], &[0]);
    assert_eq!(world.frames.len(), 2, "docking adds no frame");
    assert_eq!(world.frames[1].poses[1], [a[0], a[1] + 0.1, 0.0]);
    assert_eq!(world.docked_at[1], Some(1.0));
    let c = &world.clearance;
    assert!(c.min_all.abs() < 1e-12, "{}", c.min_all);
    assert!((c.min_undocked.clearance - 0.0005).abs() < 1e-12);
    assert_eq!(c.min_undocked.t, 1.0);
    // Pressing the docked pair 1 cm together is an overlap, but not an undocked one.
    world.t = 2.0;
    world.poses[1] = [a[0], a[1] + 0.09, 0.0];
    world.record(Phase::Reorient, None);
    assert!((world.clearance.min_all + 0.01).abs() < 1e-12);
    assert!(!world.clearance.overlap_free());
    assert_eq!(world.clearance.min_undocked.t, 1.0);
    // The recorder agrees with an independent pass over the recorded frames.
    let min_all = world.clearance.min_all;
    let tl = world.into_timeline(vec![None; 3]);
    assert_eq!(tl.frames.len(), 3);
    assert!((timeline_clearance(&tl) - min_all).abs() < 1e-15);
}

#[test]
fn each_stage_returns_its_part_and_advances_the_world() {
    let f = hexagon();
    let tr = Trajectory::parse("line").unwrap();
    let starts = random(&f, &tr, 4, Some(7));
    let object = Object::Cylinder { radius: 0.03 };
    let settings = short(0.3);
    let mut world = World::new(&f, &object, &starts, &tr, &settings);
    let placement = place::place(&world).unwrap();
    assert_eq!(placement.headings.len(), 6);
    assert_eq!(placement.slots.len(), 6);
    assert_eq!(placement.source, "optimized");
    assert!(
        world.frames.is_empty() && world.spans.is_empty(),
        "place takes no time"
    );
    let plan = assign::assign_slots(&world, &placement).unwrap();
    assert_eq!(plan.module_of_slot.len(), 6);
    assert_eq!(
        plan.slot_of_module.iter().filter(|s| s.is_none()).count(),
        1
    );
    assert!(plan.total > 0.0);
    let docking = approach::approach(&mut world, &placement, &plan).unwrap();
    assert_eq!(docking.len(), 6);
    assert_eq!(world.spans.len(), 1);
    let after_approach = world.frames.len();
    assert!(after_approach > 100);
    let reoriented = reorient::reorient(&mut world, &placement, &plan);
    assert_eq!(reoriented.headings.len(), 6);
    assert_eq!(reoriented.base_motion, 0.0);
    assert!(world.frames.len() > after_approach);
    let carried = transport::transport(&mut world, &plan, &reoriented, &placement.cage).unwrap();
    assert!((carried.report.duration - 3.0).abs() < 1e-9);
    assert!(carried.report.energy > 0.0 && carried.cond >= 1.0);
    let spans: Vec<Stage> = world.spans.iter().map(|s| s.name).collect();
    assert_eq!(spans, Stage::ALL);
    let last = world.frames.last().unwrap();
    assert_eq!(last.phase, Phase::Transport);
    assert_eq!(last.object, world.object_pose);
}

#[test]
fn the_dynamic_transport_moves_the_object_as_a_body_and_reports_the_physics() {
    let kinematic = hexagon_run("line", 3, 0.045, &short(0.3));
    assert!(kinematic.report.transport.physics.is_none());
    let dynamic = AggregateSettings {
        model: PlantModel::dynamic(),
        ..short(0.3)
    };
    let out = hexagon_run("line", 3, 0.045, &dynamic);
    let p = out.report.transport.physics.clone().unwrap();
    assert!(!p.object_escaped && p.object_max_offset < 0.006, "{p:?}");
    assert_eq!(p.escape_distance, out.report.cage.inner_clearance_radius);
    assert!(p.electrical_energy > p.copper_loss && p.copper_loss > 0.0);
    assert!(p.contact_penetration <= CONTACT_TOLERANCE);
    assert!(out.report.overlap_free);
    // The stages before the transport are the same kinematic ones.
    let k = &kinematic.report;
    assert_eq!(k.docking, out.report.docking);
    // Under the kinematic model the object sits at the structure origin; here it lags in it.
    let last = out.timeline.frames.last().unwrap();
    let klast = kinematic.timeline.frames.last().unwrap();
    assert!(last.object != klast.object);
    assert!((last.object[0] - klast.object[0]).abs() < 0.006);
    // The object's mass is the payload: none is not a body.
    let none = AggregateSettings {
        payload_mass: 0.0,
        ..dynamic
    };
    assert!(matches!(
        none.validate(),
        Err(AggregateError::Config {
            field: "payload",
            ..
        })
    ));
}

#[test]
fn the_assembled_snapshot_frames_the_structure_on_metre_axes_with_heading_arrows() {
    let out = hexagon_run("line", 3, 0.045, &short(0.3));
    let tl = &out.timeline;
    let end = out.report.span(Stage::Reorient).unwrap().end;
    let k = tl
        .frames
        .partition_point(|f| f.t < end)
        .min(tl.frames.len() - 1);
    let view = plot::frame_view(tl, k);
    // The structure (centres ± d/2) fills at least half the view in both directions.
    let f = &tl.frames[k];
    for c in 0..2 {
        let (lo, hi) = f
            .poses
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p[c]), hi.max(p[c]))
            });
        let extent = hi - lo + tl.diameter;
        assert!(
            extent >= view.half[c],
            "axis {c}: the structure spans {extent} m of a {} m view",
            2.0 * view.half[c]
        );
    }
    let dir = std::env::temp_dir().join(format!("omniform-snapshot-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let svg_path = dir.join("assembled.svg");
    plot::snapshot(&out, end, &svg_path).unwrap();
    let svg = std::fs::read_to_string(&svg_path).unwrap();
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        svg.contains("x (m)") && svg.contains("y (m)"),
        "no axis labels with units"
    );
    // Two arrow heads (a heading is an axis; filled in the plot's arrow colour) per module.
    assert_eq!(
        svg.matches(r##"fill="#D94801""##).count(),
        2 * f.poses.len()
    );
}

#[test]
fn the_states_figure_has_every_module_and_continuous_headings() {
    let out = hexagon_run("line", 3, 0.045, &short(0.3));
    let grid = plot::states_grid(&out);
    assert_eq!(grid.panels.len(), 3);
    let n = out.timeline.ids.len();
    let boundaries = out.report.stages.len() + 1;
    for panel in &grid.panels {
        assert_eq!(panel.series.len(), n + boundaries, "{}", panel.title);
        assert_eq!(panel.x_label, "t (s)");
    }
    assert!(grid.panels[0].title.contains("approach"));
    // Headings are unwrapped: no jump of 180° or more between drawn points.
    for s in &grid.panels[2].series[..n] {
        for w in s.points.windows(2) {
            assert!(
                (w[1].1 - w[0].1).abs() < 180.0,
                "{}: jump at t = {}",
                s.label,
                w[1].0
            );
        }
    }
    // x of module i follows its poses.
    let last = out.timeline.frames.last().unwrap();
    let drawn = grid.panels[0].series[0].points.last().unwrap();
    assert_eq!(drawn.1, last.poses[0][0]);
}
