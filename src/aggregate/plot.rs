//! Figures of the module and aggregation studies: a lone module's tracking (the paper's Fig. 5:
//! reference dashed, actual solid, errors per DoF), every module's path with the stages coloured
//! (Fig. 7), and an animated GIF of the whole aggregation.

use std::path::Path;

use plotters::prelude::*;

use super::{Frame, Outcome, Phase, Stage, Timeline};
use crate::plot::drawing::{centred_title, equal_ranges, metre_mesh, wheel_axle, Chart};
use crate::plot::series::{colour, distinct, module_outline, Grid, Panel, Series};
use crate::plot::{PlotError, Render};
use crate::sim::ModuleTrace;
use crate::trajectory::Trajectory;

fn draw_err<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError::Draw(format!("{e:?}"))
}

/// Every `k`-th point of `pts` and the last, so a figure stays small.
fn thin(pts: Vec<(f64, f64)>, max: usize) -> Vec<(f64, f64)> {
    if pts.len() <= max {
        return pts;
    }
    let k = pts.len().div_ceil(max);
    let last = *pts.last().unwrap_or(&(0.0, 0.0));
    let mut out: Vec<(f64, f64)> = pts.into_iter().step_by(k).collect();
    out.push(last);
    out
}

/// The lone-module figure: XY reference (dashed) and path (solid) with equal axes, then the x and
/// y errors (mm) and the heading error (deg) against time.
pub fn module_tracking_grid(title: &str, trace: &ModuleTrace) -> Grid {
    let xy = |v: &[[f64; 3]]| thin(v.iter().map(|p| (p[0], p[1])).collect(), 4000);
    let series_t = |c: usize, scale: f64| {
        thin(
            trace
                .t
                .iter()
                .zip(&trace.error)
                .map(|(&t, e)| (t, e[c] * scale))
                .collect(),
            4000,
        )
    };
    let mut outlines = Vec::new();
    if let Some(p) = trace.pose.first() {
        outlines.push((module_outline((p[0], p[1]), 0.1, 0.0), colour(7)));
    }
    let err_panel = |name: &str, unit: &str, c: usize, scale: f64, k: usize| Panel {
        title: format!("{name} error"),
        x_label: "t (s)".into(),
        y_label: format!("e_{name} ({unit})"),
        series: vec![Series::solid("", series_t(c, scale), colour(k))],
        ..Panel::default()
    };
    Grid {
        title: title.to_string(),
        cols: 2,
        panel_size: (520, 400),
        panels: vec![
            Panel {
                title: "path".into(),
                x_label: "x (m)".into(),
                y_label: "y (m)".into(),
                series: vec![
                    Series::dashed("reference", xy(&trace.reference), colour(7)),
                    Series::solid("module", xy(&trace.pose), colour(0)),
                ],
                outlines,
                equal_axes: true,
                ..Panel::default()
            },
            err_panel("x", "mm", 0, 1e3, 0),
            err_panel("y", "mm", 1, 1e3, 1),
            err_panel("θ", "deg", 2, 180.0 / std::f64::consts::PI, 2),
        ],
    }
}

fn phase_colour(phase: Phase) -> RGBColor {
    match phase {
        Phase::Approach => colour(0),
        Phase::Dock => colour(1),
        Phase::Reorient => colour(4),
        Phase::Transport => colour(2),
    }
}

/// Legend text of a path drawn in `phase`.
fn phase_label(phase: Phase) -> &'static str {
    match phase {
        Phase::Approach => "approach",
        Phase::Dock => "final approach (docking)",
        Phase::Reorient => "reorient",
        Phase::Transport => "transport",
    }
}

/// The object's outline at `pose` (x m, y m, ψ rad) as plot points.
fn object_outline(tl: &Timeline, pose: [f64; 3]) -> Vec<(f64, f64)> {
    tl.object
        .outline(pose)
        .iter()
        .map(|q| (q[0], q[1]))
        .collect()
}

/// Module `i`'s own moves as solid series, one per run of frames in one phase, each phase
/// labelled the first time it appears (`labelled`, indexed by phase).
fn module_path_series(tl: &Timeline, i: usize, labelled: &mut [bool; 4], series: &mut Vec<Series>) {
    let mut flush = |run: &mut Vec<(f64, f64)>, kind: Option<Phase>, series: &mut Vec<Series>| {
        if let Some(k) = kind {
            if run.len() > 1 {
                let label = if labelled[k as usize] {
                    String::new()
                } else {
                    labelled[k as usize] = true;
                    phase_label(k).to_string()
                };
                series.push(Series::solid(
                    label,
                    thin(std::mem::take(run), 1500),
                    phase_colour(k),
                ));
            }
        }
        run.clear();
    };
    let mut run: Vec<(f64, f64)> = Vec::new();
    let mut kind: Option<Phase> = None;
    for f in &tl.frames {
        let k = (f.moving == Some(i)).then_some(f.phase);
        let p = (f.poses[i][0], f.poses[i][1]);
        if k != kind {
            let last = run.last().copied();
            flush(&mut run, kind, series);
            kind = k;
            if let Some(l) = last {
                if k.is_some() {
                    run.push(l);
                }
            }
        }
        if kind.is_some() {
            run.push(p);
        }
    }
    flush(&mut run, kind, series);
}

/// The transport: the path of the structure origin (carrying the object) and its reference.
fn transport_series(outcome: &Outcome, trajectory: &Trajectory, series: &mut Vec<Series>) {
    let carried: Vec<(f64, f64)> = outcome
        .timeline
        .frames
        .iter()
        .filter(|f| f.phase == Phase::Transport)
        .map(|f| (f.object[0], f.object[1]))
        .collect();
    if carried.len() > 1 {
        series.push(Series::solid(
            "transport (structure origin)",
            thin(carried, 1500),
            phase_colour(Phase::Transport),
        ));
    }
    if let Some(tr) = outcome.report.span(Stage::Transport) {
        let dur = tr.end - tr.start;
        let k = 400usize;
        let pts: Vec<(f64, f64)> = (0..=k)
            .map(|j| {
                let p = trajectory.sample(dur * j as f64 / k as f64).pose;
                (p[0], p[1])
            })
            .collect();
        series.push(Series::dashed("transport reference", pts, colour(7)));
    }
}

/// Contours of the paths figure: the starts (grey) and the object there, then the assembled
/// structure (end of the reorientation) and the final one (blue), each with the object (red).
fn path_outlines(tl: &Timeline) -> Vec<(Vec<(f64, f64)>, RGBColor)> {
    let mut outlines = Vec::new();
    if let Some(f0) = tl.frames.first() {
        for p in &f0.poses {
            outlines.push((module_outline((p[0], p[1]), tl.diameter, 0.0), colour(7)));
        }
        outlines.push((object_outline(tl, f0.object), colour(3)));
    }
    for f in [
        tl.frames.iter().rfind(|f| f.phase == Phase::Reorient),
        tl.frames.last(),
    ]
    .into_iter()
    .flatten()
    {
        for (i, p) in f.poses.iter().enumerate() {
            if tl.slots[i].is_some() {
                outlines.push((module_outline((p[0], p[1]), tl.diameter, 0.0), colour(0)));
            }
        }
        outlines.push((object_outline(tl, f.object), colour(3)));
    }
    outlines
}

/// The paths figure (Fig. 7): every module's path coloured by stage (approach, final approach
/// along the docking face normal, transport), the start contours (grey), the assembled structure,
/// the object, and the transport reference of the structure origin (dashed).
pub fn paths_grid(outcome: &Outcome, trajectory: &Trajectory) -> Grid {
    let tl = &outcome.timeline;
    let mut series: Vec<Series> = Vec::new();
    let mut labelled = [false; 4];
    for i in 0..tl.ids.len() {
        module_path_series(tl, i, &mut labelled, &mut series);
    }
    transport_series(outcome, trajectory, &mut series);
    let r = &outcome.report;
    Grid {
        title: format!(
            "{}: aggregation around {}, transport on {}; min clearance {:.1} mm",
            r.formation,
            r.object,
            r.transport.trajectory.split(':').next().unwrap_or(""),
            r.min_clearance_undocked.clearance * 1e3
        ),
        cols: 1,
        panel_size: (1000, 900),
        panels: vec![Panel {
            title: "module paths by stage (grey: starts; blue: assembled and final structure; red: object)"
                .into(),
            x_label: "x (m)".into(),
            y_label: "y (m)".into(),
            series,
            outlines: path_outlines(tl),
            equal_axes: true,
            ..Panel::default()
        }],
    }
}

/// A view (centre, half-sizes, m) holding every point of `pts` padded by one module diameter `d`.
fn view_of(pts: impl Iterator<Item = [f64; 2]>, d: f64) -> View {
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    for p in pts.filter(|p| p[0].is_finite() && p[1].is_finite()) {
        lo = [lo[0].min(p[0]), lo[1].min(p[1])];
        hi = [hi[0].max(p[0]), hi[1].max(p[1])];
    }
    if !lo[0].is_finite() {
        return View {
            centre: [0.0, 0.0],
            half: [1.0, 1.0],
        };
    }
    View {
        centre: [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])],
        half: [0.5 * (hi[0] - lo[0]) + d, 0.5 * (hi[1] - lo[1]) + d],
    }
}

/// What a frame shows: the centre (m) and the half-sizes (m) that must be visible.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct View {
    /// Centre of the view, m.
    pub(super) centre: [f64; 2],
    /// Half-width and half-height that must be visible, m.
    pub(super) half: [f64; 2],
}

/// Every module centre and object outline point of `frames`.
fn frame_points<'a>(tl: &'a Timeline, frames: &'a [Frame]) -> impl Iterator<Item = [f64; 2]> + 'a {
    frames.iter().flat_map(move |f| {
        let object = object_outline(tl, f.object).into_iter().map(|q| [q.0, q.1]);
        f.poses.iter().map(|p| [p[0], p[1]]).chain(object)
    })
}

/// The animation's fixed view: every module and the object at all times.
fn world_view(outcome: &Outcome) -> View {
    let tl = &outcome.timeline;
    view_of(frame_points(tl, &tl.frames), tl.diameter)
}

/// The view of frame `k` alone, so a snapshot of the assembled structure frames it.
pub(super) fn frame_view(tl: &Timeline, k: usize) -> View {
    view_of(frame_points(tl, &tl.frames[k..=k]), tl.diameter)
}

/// Colour of module `i` in frame `f`: its stage colour while it moves, blue once docked (or
/// assembled), grey while it waits.
fn module_colour(tl: &Timeline, f: &Frame, i: usize) -> RGBColor {
    if f.moving == Some(i) {
        phase_colour(f.phase)
    } else if (matches!(f.phase, Phase::Transport | Phase::Reorient) && tl.slots[i].is_some())
        || tl.docked_at[i].is_some_and(|t| t <= f.t)
    {
        colour(0)
    } else {
        colour(7)
    }
}

/// Draws module `i` of frame `f`: its body in [`module_colour`] and its wheel heading as an arrow
/// (the convention of `plot`); `module_px` is how many pixels one diameter spans.
fn draw_module<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    tl: &Timeline,
    f: &Frame,
    i: usize,
    module_px: f64,
) -> Result<(), PlotError> {
    let p = f.poses[i];
    let col = module_colour(tl, f, i);
    let outline = module_outline((p[0], p[1]), tl.diameter, 0.0);
    chart
        .draw_series(std::iter::once(Polygon::new(
            outline.clone(),
            col.mix(0.25).filled(),
        )))
        .map_err(draw_err)?;
    let mut closed = outline;
    closed.push(closed[0]);
    chart
        .draw_series(std::iter::once(PathElement::new(
            closed,
            col.stroke_width(1),
        )))
        .map_err(draw_err)?;
    wheel_axle(chart, [p[0], p[1]], p[2], tl.diameter, module_px)
}

/// Height of a frame's title band, pixels.
const FRAME_TITLE: u32 = 30;
/// Margin around a frame's chart, pixels.
const FRAME_MARGIN: u32 = 10;
/// Height of a frame's x tick and axis labels, pixels.
const FRAME_X_LABELS: u32 = 42;
/// Width of a frame's y tick and axis labels, pixels.
const FRAME_Y_LABELS: u32 = 62;

/// Draws one instant of the run on equal axes in metres over `view`: object (red), modules (blue
/// once docked, orange or blue while they move, grey while they wait) with their wheel headings as
/// arrows, and the trail of the structure origin during transport.
fn draw_frame<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    outcome: &Outcome,
    frame: usize,
    view: View,
) -> Result<(), PlotError> {
    let tl = &outcome.timeline;
    let f = &tl.frames[frame];
    root.fill(&WHITE).map_err(draw_err)?;
    let what = match (f.phase, f.moving) {
        (Phase::Approach | Phase::Dock, Some(m)) => format!("{} ({})", f.phase.name(), tl.ids[m]),
        (s, _) => s.name().to_string(),
    };
    let (title_area, chart_area) = root.split_vertically(FRAME_TITLE);
    let (w, h) = chart_area.dim_in_pixel();
    centred_title(
        &title_area,
        &format!("{}: t = {:.1} s, {what}", outcome.report.formation, f.t),
        18.0,
    )?;
    let px = (
        w.saturating_sub(2 * FRAME_MARGIN + FRAME_Y_LABELS),
        h.saturating_sub(2 * FRAME_MARGIN + FRAME_X_LABELS),
    );
    let (xr, yr) = equal_ranges(px, view.centre, view.half);
    let mut chart = ChartBuilder::on(&chart_area)
        .margin(FRAME_MARGIN)
        .x_label_area_size(FRAME_X_LABELS)
        .y_label_area_size(FRAME_Y_LABELS)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(draw_err)?;
    metre_mesh(&mut chart, xr, yr)?;
    let module_px = tl.diameter * px.0.max(1) as f64 / (xr.1 - xr.0);
    if f.phase == Phase::Transport {
        let trail: Vec<(f64, f64)> = tl.frames[..=frame]
            .iter()
            .filter(|g| g.phase == Phase::Transport)
            .map(|g| (g.object[0], g.object[1]))
            .collect();
        chart
            .draw_series(std::iter::once(PathElement::new(
                thin(trail, 500),
                phase_colour(Phase::Transport).stroke_width(2),
            )))
            .map_err(draw_err)?;
    }
    let o = object_outline(tl, f.object);
    chart
        .draw_series(std::iter::once(Polygon::new(
            o,
            colour(3).mix(0.35).filled(),
        )))
        .map_err(draw_err)?;
    for i in 0..f.poses.len() {
        draw_module(&mut chart, tl, f, i, module_px)?;
    }
    Ok(())
}

struct Snapshot<'a> {
    outcome: &'a Outcome,
    frame: usize,
    size: (u32, u32),
}

impl Render for Snapshot<'_> {
    fn size(&self) -> (u32, u32) {
        self.size
    }
    fn render<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), PlotError> {
        let view = frame_view(&self.outcome.timeline, self.frame);
        draw_frame(root, self.outcome, self.frame, view)
    }
}

/// Draws the run at time `t` (s; the nearest later frame) to `path` (.png or .svg) like one frame
/// of the animation, but framed on that instant's modules and object.
pub fn snapshot(outcome: &Outcome, t: f64, path: &Path) -> Result<(), PlotError> {
    let frames = &outcome.timeline.frames;
    if frames.is_empty() {
        return Err(PlotError::Draw("no frames to draw".into()));
    }
    let frame = frames.partition_point(|f| f.t < t).min(frames.len() - 1);
    crate::plot::save(
        &Snapshot {
            outcome,
            frame,
            size: (560, 560),
        },
        path,
    )
}

/// Writes the animation of the whole run as an animated GIF (`path` should end in .gif): about
/// `frames` frames of `size` pixels, `delay_ms` apart, atomically (temporary file, then rename).
pub fn animate(
    outcome: &Outcome,
    path: &Path,
    frames: usize,
    size: (u32, u32),
    delay_ms: u32,
) -> Result<(), PlotError> {
    crate::plot::ensure_font()?;
    let tl = &outcome.timeline;
    let (Some(first), Some(last)) = (tl.frames.first(), tl.frames.last()) else {
        return Err(PlotError::Draw("no frames to animate".into()));
    };
    let every = ((last.t - first.t) / frames.max(2).saturating_sub(1) as f64).max(1e-9);
    let picked = tl.sampled_indices(every);
    let view = world_view(outcome);
    let tmp = {
        let mut s = crate::io::temp_path(path).into_os_string();
        s.push(".gif");
        std::path::PathBuf::from(s)
    };
    let result = gif_frames(&tmp, size, delay_ms, |root| {
        for &k in &picked {
            draw_frame(root, outcome, k, view)?;
            root.present().map_err(draw_err)?;
        }
        Ok(())
    });
    let result = result.and_then(|()| {
        std::fs::rename(&tmp, path).map_err(|source| PlotError::Io {
            path: path.to_path_buf(),
            source,
        })
    });
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Opens the GIF `path` (`size` pixels, `delay_ms` between frames) and lets `draw` present its frames.
#[cfg(not(target_arch = "wasm32"))]
fn gif_frames(
    path: &Path,
    size: (u32, u32),
    delay_ms: u32,
    draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    let root = BitMapBackend::gif(path, size, delay_ms)
        .map_err(draw_err)?
        .into_drawing_area();
    draw(&root)
}

/// GIF files are not written in the browser build (wasm32 has no file-backed bitmap).
#[cfg(target_arch = "wasm32")]
fn gif_frames(
    path: &Path,
    _size: (u32, u32),
    _delay_ms: u32,
    _draw: impl FnOnce(&DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>) -> Result<(), PlotError>,
) -> Result<(), PlotError> {
    Err(PlotError::Draw(format!(
        "{}: GIF files are not written in the browser build",
        path.display()
    )))
}

/// The paper's Fig. 7b: every module's x and y (m) and wheel heading (deg, unwrapped) against
/// time over the whole aggregation, one colour per module, the stage boundaries dashed grey.
pub fn states_grid(outcome: &Outcome) -> Grid {
    let r = &outcome.report;
    let stages: Vec<String> = r
        .stages
        .iter()
        .map(|s| format!("{} {:.1}–{:.1} s", s.name.name(), s.start, s.end))
        .collect();
    Grid {
        title: format!(
            "{}: module positions and wheel headings over time (paper Fig. 7b)",
            r.formation
        ),
        cols: 1,
        panel_size: (1000, 320),
        panels: vec![
            state_panel(
                outcome,
                0,
                &format!("x position; stages (dashed): {}", stages.join(", ")),
                "x (m)",
            ),
            state_panel(outcome, 1, "y position", "y (m)"),
            state_panel(outcome, 2, "wheel heading", "θ (deg)"),
        ],
    }
}

/// Component `c` (0 = x m, 1 = y m, 2 = heading, drawn in degrees and unwrapped) of every module's
/// pose against time, with a dashed vertical line at every stage boundary.
fn state_panel(outcome: &Outcome, c: usize, title: &str, y_label: &str) -> Panel {
    let tl = &outcome.timeline;
    let n = tl.ids.len();
    let mut series = Vec::with_capacity(n + 4);
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for i in 0..n {
        let mut prev: Option<f64> = None;
        let pts: Vec<(f64, f64)> = tl
            .frames
            .iter()
            .map(|f| {
                let raw = f.poses[i][c];
                let v = match (c, prev) {
                    (2, Some(p)) => p + crate::trajectory::wrap_angle(raw - p),
                    _ => raw,
                };
                prev = Some(v);
                let y = if c == 2 { v.to_degrees() } else { v };
                (lo, hi) = (lo.min(y), hi.max(y));
                (f.t, y)
            })
            .collect();
        let label = if n <= 12 {
            tl.ids[i].clone()
        } else {
            String::new()
        };
        series.push(Series {
            width: 1,
            ..Series::solid(label, thin(pts, 1500), distinct(i, n))
        });
    }
    if lo.is_finite() {
        let boundaries = outcome.report.stages.iter().map(|s| s.start);
        let last = outcome.report.stages.last().map(|s| s.end);
        for t in boundaries.chain(last) {
            series.push(Series {
                width: 1,
                ..Series::dashed("", vec![(t, lo), (t, hi)], colour(7))
            });
        }
    }
    Panel {
        title: title.to_string(),
        x_label: "t (s)".into(),
        y_label: y_label.to_string(),
        series,
        ..Panel::default()
    }
}
