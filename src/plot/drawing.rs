//! Layout and rendering of a formation drawing on any plotters backend.
//!
//! The figure size is chosen from the formation's extent so that one metre is the same number of
//! pixels along x and y (equal axis scale); the data ranges are then widened to fill the plotting
//! area exactly.

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};
use plotters::style::FontStyle;

use super::{Caption, PlotError};
use crate::formation::Formation;

/// Light fill of a module contour.
const MODULE_FILL: RGBColor = RGBColor(222, 235, 247);
/// Outline of a module contour.
const MODULE_EDGE: RGBColor = RGBColor(49, 110, 170);
/// Dock edges between the centers of docked modules.
const DOCK: RGBColor = RGBColor(140, 140, 140);
/// Wheel heading arrows.
pub(crate) const ARROW: RGBColor = RGBColor(217, 72, 1);
/// Structure origin and its x/y axes.
const AXES: RGBColor = RGBColor(30, 30, 30);

/// Height of the title band, pixels.
const TITLE_H: u32 = 44;
/// Margin around the chart, pixels.
const MARGIN: u32 = 12;
/// Height of the x tick-label and axis-label area, pixels.
const X_LABEL_AREA: u32 = 50;
/// Width of the y tick-label and axis-label area, pixels.
const Y_LABEL_AREA: u32 = 74;
/// Caption line height and font size, pixels.
const CAPTION_LINE: u32 = 20;
const CAPTION_FONT: f64 = 14.0;
/// Largest and smallest plotting area, pixels.
const PLOT_MAX: (f64, f64) = (720.0, 600.0);
const PLOT_MIN: (u32, u32) = (320, 240);

/// Number of faces of the module contour.
const FACES: usize = 24;
/// Wheel arrow length as a fraction of d.
const ARROW_LEN: f64 = 0.8;
/// Structure-axis length as a fraction of d.
const AXIS_LEN: f64 = 0.4;
/// Padding around the drawing as a fraction of d.
const PAD: f64 = 0.15;

/// The chart a figure is drawn on: metres along both axes.
pub(crate) type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Maps a plotters error into [`PlotError::Draw`].
pub(super) fn draw_err<E: std::error::Error + Send + Sync>(
    e: DrawingAreaErrorKind<E>,
) -> PlotError {
    PlotError::Draw(e.to_string())
}

fn invalid(msg: impl Into<String>) -> PlotError {
    PlotError::InvalidFormation(msg.into())
}

/// Everything needed to render one formation drawing, with its layout fixed.
pub(super) struct Figure {
    name: String,
    centers: Vec<[f64; 2]>,
    ids: Vec<String>,
    headings: Vec<Option<f64>>,
    docks: Vec<(usize, usize)>,
    diameter: f64,
    origin: [f64; 2],
    caption_lines: Vec<String>,
    width: u32,
    height: u32,
    /// Pixels per metre, the same along x and y.
    scale: f64,
    x_range: (f64, f64),
    y_range: (f64, f64),
}

impl Figure {
    /// Validates the formation and fixes the layout. Needs the bundled font registered.
    pub(super) fn new(formation: &Formation, caption: &Caption) -> Result<Figure, PlotError> {
        let n = formation.modules.len();
        if n == 0 {
            return Err(invalid("the formation has no modules"));
        }
        let d = formation.module_diameter;
        if !(d.is_finite() && d > 0.0) {
            return Err(invalid(format!(
                "module diameter must be a positive number of metres, got {d}"
            )));
        }
        for m in &formation.modules {
            if !(m.x.is_finite() && m.y.is_finite()) {
                return Err(invalid(format!(
                    "module \"{}\" has a non-finite center ({}, {})",
                    m.id, m.x, m.y
                )));
            }
        }
        for &(i, j) in &formation.docks {
            if i >= n || j >= n {
                return Err(invalid(format!(
                    "dock ({i}, {j}) refers to a module index ≥ {n}"
                )));
            }
        }
        let origin = formation.origin_point();
        if !(origin[0].is_finite() && origin[1].is_finite()) {
            return Err(invalid("the structure origin is not finite"));
        }
        let centers: Vec<[f64; 2]> = formation.modules.iter().map(|m| [m.x, m.y]).collect();

        // Extent of everything drawn, metres.
        let circumradius = contour_circumradius(d);
        let axis_reach = (AXIS_LEN + 0.05) * d;
        let mut lo = [origin[0] - 0.15 * d, origin[1] - 0.15 * d];
        let mut hi = [origin[0] + axis_reach, origin[1] + axis_reach];
        for c in &centers {
            for k in 0..2 {
                lo[k] = lo[k].min(c[k] - circumradius);
                hi[k] = hi[k].max(c[k] + circumradius);
            }
        }
        let pad = PAD * d;
        let (dw, dh) = (hi[0] - lo[0] + 2.0 * pad, hi[1] - lo[1] + 2.0 * pad);
        let mid = [(lo[0] + hi[0]) / 2.0, (lo[1] + hi[1]) / 2.0];
        let scale = (PLOT_MAX.0 / dw).min(PLOT_MAX.1 / dh);
        if !(scale.is_finite() && scale > 0.0 && mid[0].is_finite() && mid[1].is_finite()) {
            return Err(invalid(format!(
                "the formation's extent ({dw} m × {dh} m) cannot be drawn"
            )));
        }

        let caption_lines = caption_lines(formation, caption);
        let caption_font = FontDesc::new(FontFamily::SansSerif, CAPTION_FONT, FontStyle::Normal);
        let title_font = title_font();
        let mut text_w = title_font
            .box_size(&formation.name)
            .map_err(|e| PlotError::Draw(e.to_string()))?
            .0
            + 2 * MARGIN;
        for line in &caption_lines {
            let (w, _) = caption_font
                .box_size(line)
                .map_err(|e| PlotError::Draw(e.to_string()))?;
            text_w = text_w.max(w + 2 * MARGIN);
        }

        let extra_w = 2 * MARGIN + Y_LABEL_AREA;
        let mut pw = ((dw * scale).round() as u32).max(PLOT_MIN.0);
        let ph = ((dh * scale).round() as u32).max(PLOT_MIN.1);
        // Long captions widen the figure; the x range widens with it.
        pw = pw.max(text_w.saturating_sub(extra_w)).min(4000);
        let width = pw + extra_w;
        let height = TITLE_H + ph + 2 * MARGIN + X_LABEL_AREA + caption_height(&caption_lines);
        let (hx, hy) = (pw as f64 / (2.0 * scale), ph as f64 / (2.0 * scale));
        Ok(Figure {
            name: formation.name.clone(),
            centers,
            ids: formation.modules.iter().map(|m| m.id.clone()).collect(),
            headings: formation.modules.iter().map(|m| m.heading).collect(),
            docks: formation.docks.clone(),
            diameter: d,
            origin,
            caption_lines,
            width,
            height,
            scale,
            x_range: (mid[0] - hx, mid[0] + hx),
            y_range: (mid[1] - hy, mid[1] + hy),
        })
    }

    /// Figure size in pixels (width, height).
    pub(super) fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// Pixel size of the plotting area (inside the axes).
    #[cfg(test)]
    fn plot_area(&self) -> (u32, u32) {
        (
            self.width - 2 * MARGIN - Y_LABEL_AREA,
            self.height - TITLE_H - 2 * MARGIN - X_LABEL_AREA - caption_height(&self.caption_lines),
        )
    }

    /// Draws the whole figure onto `root`.
    pub(super) fn render<DB: DrawingBackend>(
        &self,
        root: &DrawingArea<DB, Shift>,
    ) -> Result<(), PlotError> {
        root.fill(&WHITE).map_err(draw_err)?;
        let (title_area, rest) = root.split_vertically(TITLE_H);
        let chart_h = self.height - TITLE_H - caption_height(&self.caption_lines);
        let (chart_area, caption_area) = rest.split_vertically(chart_h);

        let title_style = TextStyle::from(title_font())
            .color(&BLACK)
            .pos(Pos::new(HPos::Center, VPos::Center));
        title_area
            .draw(&Text::new(
                self.name.clone(),
                ((self.width / 2) as i32, (TITLE_H / 2 + 4) as i32),
                title_style,
            ))
            .map_err(draw_err)?;

        let caption_style = text_style(CAPTION_FONT, HPos::Left, VPos::Top);
        for (k, line) in self.caption_lines.iter().enumerate() {
            caption_area
                .draw(&Text::new(
                    line.clone(),
                    (MARGIN as i32, (4 + k as u32 * CAPTION_LINE) as i32),
                    caption_style.clone(),
                ))
                .map_err(draw_err)?;
        }
        let legend_y = (4 + self.caption_lines.len() as u32 * CAPTION_LINE) as i32;
        self.draw_legend(&caption_area, legend_y, &caption_style)?;

        let mut chart = ChartBuilder::on(&chart_area)
            .margin(MARGIN)
            .x_label_area_size(X_LABEL_AREA)
            .y_label_area_size(Y_LABEL_AREA)
            .build_cartesian_2d(
                self.x_range.0..self.x_range.1,
                self.y_range.0..self.y_range.1,
            )
            .map_err(draw_err)?;

        metre_mesh(&mut chart, self.x_range, self.y_range)?;
        self.draw_modules(&mut chart)?;
        self.draw_arrows(&mut chart)?;
        self.draw_ids(&mut chart)
    }

    /// The legend row under the caption: what the orange double-headed line (a wheel heading, an
    /// axis) and the grey line (a dock) mean, each only when the figure has one.
    fn draw_legend<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        y: i32,
        style: &TextStyle,
    ) -> Result<(), PlotError> {
        let mid = y + (CAPTION_FONT / 2.0) as i32 + 1;
        let mut x = MARGIN as i32;
        let has_heading = self.headings.iter().any(|h| h.is_some_and(f64::is_finite));
        let entries = [
            (
                has_heading,
                ARROW,
                "wheel heading (an axis: θ and θ + π are the same)",
            ),
            (!self.docks.is_empty(), DOCK, "dock"),
        ];
        for (shown, colour, text) in entries {
            if !shown {
                continue;
            }
            let line = stroke(colour, 2);
            area.draw(&PathElement::new(vec![(x + 3, mid), (x + 27, mid)], line))
                .map_err(draw_err)?;
            if colour == ARROW {
                for (tip, back) in [(x, x + 7), (x + 30, x + 23)] {
                    let head = vec![(tip, mid), (back, mid - 4), (back, mid + 4)];
                    area.draw(&Polygon::new(head, ARROW.filled()))
                        .map_err(draw_err)?;
                }
            }
            area.draw(&Text::new(text.to_string(), (x + 38, y), style.clone()))
                .map_err(draw_err)?;
            let (w, _) = style
                .font
                .box_size(text)
                .map_err(|e| PlotError::Draw(e.to_string()))?;
            x += 38 + w as i32 + 24;
        }
        Ok(())
    }

    /// The docked center distance d (m) and how many pixels it spans.
    fn module_size(&self) -> (f64, f64) {
        (self.diameter, self.diameter * self.scale)
    }

    /// Module contours (light fill, then outline) and dock edges.
    fn draw_modules<DB: DrawingBackend>(&self, chart: &mut Chart<'_, DB>) -> Result<(), PlotError> {
        let (d, module_px) = self.module_size();
        let thin = stroke(MODULE_EDGE, if module_px > 40.0 { 2 } else { 1 });

        // Module contours: light fill, then outline.
        chart
            .draw_series(
                self.centers
                    .iter()
                    .map(|c| Polygon::new(contour(*c, d), MODULE_FILL.filled())),
            )
            .map_err(draw_err)?;
        chart
            .draw_series(self.centers.iter().map(|c| {
                let mut pts = contour(*c, d);
                pts.push(pts[0]);
                PathElement::new(pts, thin)
            }))
            .map_err(draw_err)?;

        // Dock edges.
        let dock_style = stroke(DOCK, if module_px > 40.0 { 2 } else { 1 });
        chart
            .draw_series(self.docks.iter().map(|&(i, j)| {
                let (a, b) = (self.centers[i], self.centers[j]);
                PathElement::new(vec![(a[0], a[1]), (b[0], b[1])], dock_style)
            }))
            .map_err(draw_err)?;
        Ok(())
    }

    /// Wheel headings (an arrow of length 0.8·d through each module center), then the structure
    /// origin and its axes.
    fn draw_arrows<DB: DrawingBackend>(&self, chart: &mut Chart<'_, DB>) -> Result<(), PlotError> {
        let (d, module_px) = self.module_size();
        for (c, h) in self.centers.iter().zip(&self.headings) {
            let Some(theta) = h.filter(|t| t.is_finite()) else {
                continue;
            };
            wheel_axle(chart, *c, theta, d, module_px)?;
        }
        // The structure origin and its x/y axes, over the arrows; labels beside the tips.
        let o = self.origin;
        let axis_style = stroke(AXES, if module_px > 80.0 { 2 } else { 1 });
        let axis_font = ("sans-serif", (module_px * 0.15).clamp(10.0, 15.0))
            .into_font()
            .color(&AXES)
            .pos(Pos::new(HPos::Center, VPos::Center));
        let side = 0.09 * d;
        for (dir, label, at) in [
            ([1.0, 0.0], "x", (o[0] + (AXIS_LEN - 0.04) * d, o[1] - side)),
            ([0.0, 1.0], "y", (o[0] - side, o[1] + (AXIS_LEN - 0.04) * d)),
        ] {
            let (shaft, head) = arrow(o, dir, 0.0, AXIS_LEN * d, 0.08 * d, 0.03 * d);
            draw_arrow(chart, shaft, head, axis_style)?;
            chart
                .draw_series([Text::new(label.to_string(), at, axis_font.clone())])
                .map_err(draw_err)?;
        }
        chart
            .draw_series([Circle::new((o[0], o[1]), 3, AXES.filled())])
            .map_err(draw_err)?;
        Ok(())
    }

    /// Module ids beside the centre, off the heading's line: a quarter of d from the centre at
    /// right angles to the heading (at the centre when the heading is unknown).
    fn draw_ids<DB: DrawingBackend>(&self, chart: &mut Chart<'_, DB>) -> Result<(), PlotError> {
        let (d, module_px) = self.module_size();
        let id_px = (module_px * 0.17).clamp(10.0, 16.0);
        let id_style = text_style(id_px, HPos::Center, VPos::Center);
        for ((c, id), h) in self.centers.iter().zip(&self.ids).zip(&self.headings) {
            let at = match h.filter(|t| t.is_finite()) {
                Some(t) => (c[0] - 0.25 * d * t.sin(), c[1] + 0.25 * d * t.cos()),
                None => (c[0], c[1]),
            };
            chart
                .draw_series([Text::new(id.clone(), at, id_style.clone())])
                .map_err(draw_err)?;
        }
        Ok(())
    }
}

/// The grid, ticks and "x (m)" / "y (m)" axis labels of a chart in metres over `x_range` ×
/// `y_range`, with about one tick every 90 px (x) and 70 px (y) and as many decimals as they need.
pub(crate) fn metre_mesh<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    x_range: (f64, f64),
    y_range: (f64, f64),
) -> Result<(), PlotError> {
    let (pw, ph) = chart.plotting_area().dim_in_pixel();
    let nx = (pw / 90).max(3) as usize;
    let ny = (ph / 70).max(3) as usize;
    let dec_x = tick_decimals((x_range.1 - x_range.0) / nx as f64);
    let dec_y = tick_decimals((y_range.1 - y_range.0) / ny as f64);
    let fmt_x = move |v: &f64| fmt_tick(*v, dec_x);
    let fmt_y = move |v: &f64| fmt_tick(*v, dec_y);
    chart
        .configure_mesh()
        .x_labels(nx)
        .y_labels(ny)
        .x_label_formatter(&fmt_x)
        .y_label_formatter(&fmt_y)
        .x_desc("x (m)")
        .y_desc("y (m)")
        .axis_desc_style(("sans-serif", 15))
        .label_style(("sans-serif", 12))
        .bold_line_style(RGBColor(220, 220, 220))
        .light_line_style(RGBColor(242, 242, 242))
        .draw()
        .map_err(draw_err)
}

/// Black sans-serif text of `size` pixels anchored at (`h`, `v`).
pub(crate) fn text_style(size: f64, h: HPos, v: VPos) -> TextStyle<'static> {
    ("sans-serif", size)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(h, v))
}

/// Writes `text` centred in `area` in a sans-serif font of `size` pixels.
pub(crate) fn centred_title<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    text: &str,
    size: f64,
) -> Result<(), PlotError> {
    let (w, h) = area.dim_in_pixel();
    let style = ("sans-serif", size)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Center, VPos::Center));
    area.draw(&Text::new(
        text.to_string(),
        ((w / 2) as i32, (h / 2 + 2) as i32),
        style,
    ))
    .map_err(draw_err)
}

/// Data ranges (m) centred on `centre` that hold a box of half-sizes `half` (m) and fill a
/// plotting area of `px` pixels with the same number of pixels per metre along x and y.
pub(crate) fn equal_ranges(
    px: (u32, u32),
    centre: [f64; 2],
    half: [f64; 2],
) -> ((f64, f64), (f64, f64)) {
    let (pw, ph) = (px.0.max(1) as f64, px.1.max(1) as f64);
    let scale = (pw / (2.0 * half[0].max(1e-9))).min(ph / (2.0 * half[1].max(1e-9)));
    let (hx, hy) = (0.5 * pw / scale, 0.5 * ph / scale);
    (
        (centre[0] - hx, centre[0] + hx),
        (centre[1] - hy, centre[1] + hy),
    )
}

/// An unfilled style: lines of `colour`, `width` pixels wide.
pub(crate) fn stroke(colour: RGBColor, width: u32) -> ShapeStyle {
    ShapeStyle {
        color: colour.to_rgba(),
        filled: false,
        stroke_width: width,
    }
}

/// A wheel heading θ (rad) as the figures draw it: an axis, not a rolling direction (θ ≡ θ + π),
/// so a double-headed line of length 0.8·d (m) through the module centre `c` (m), its stroke
/// width scaled with the module's size on screen (`module_px`, pixels per d).
pub(crate) fn wheel_axle<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    c: [f64; 2],
    theta: f64,
    d: f64,
    module_px: f64,
) -> Result<(), PlotError> {
    let arrow_w = (module_px / 45.0).round().clamp(1.0, 3.0) as u32;
    let half = ARROW_LEN * d / 2.0;
    let style = stroke(ARROW, arrow_w);
    let (head_len, head_half) = (0.13 * d, 0.06 * d);
    for u in [[theta.cos(), theta.sin()], [-theta.cos(), -theta.sin()]] {
        let (shaft, head) = arrow(c, u, 0.0, half, head_len, head_half);
        draw_arrow(chart, shaft, head, style)?;
    }
    Ok(())
}

/// An arrow: its shaft stroked in `style`, its head filled in the same colour.
pub(crate) fn draw_arrow<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    shaft: Pts,
    head: Pts,
    style: ShapeStyle,
) -> Result<(), PlotError> {
    chart
        .draw_series([PathElement::new(shaft, style)])
        .map_err(draw_err)?;
    chart
        .draw_series([Polygon::new(head, style.color.filled())])
        .map_err(draw_err)?;
    Ok(())
}

fn title_font() -> FontDesc<'static> {
    FontDesc::new(FontFamily::SansSerif, 22.0, FontStyle::Bold)
}

/// Caption lines plus the legend row, pixels.
fn caption_height(lines: &[String]) -> u32 {
    8 + (lines.len() as u32 + 1) * CAPTION_LINE + 4
}

/// Circumradius of the module contour: a regular 24-gon with inradius d/2, metres.
fn contour_circumradius(d: f64) -> f64 {
    (d / 2.0) / (std::f64::consts::PI / FACES as f64).cos()
}

/// Vertices of the 24-gon contour around `c`: faces centred every 15°, vertices at 7.5° + 15°·k.
fn contour(c: [f64; 2], d: f64) -> Vec<(f64, f64)> {
    let r = contour_circumradius(d);
    let step = 2.0 * std::f64::consts::PI / FACES as f64;
    (0..FACES)
        .map(|k| {
            let a = step / 2.0 + step * k as f64;
            (c[0] + r * a.cos(), c[1] + r * a.sin())
        })
        .collect()
}

/// A polyline or polygon in data coordinates, metres.
pub(crate) type Pts = Vec<(f64, f64)>;

/// An arrow along unit direction `u` from `c + from·u` to `c + to·u` (metres): the shaft, which
/// stops at the base of the head, and the head triangle of length `head_len` and half-width
/// `head_half`.
pub(crate) fn arrow(
    c: [f64; 2],
    u: [f64; 2],
    from: f64,
    to: f64,
    head_len: f64,
    head_half: f64,
) -> (Pts, Pts) {
    let at = |s: f64, t: f64| (c[0] + s * u[0] - t * u[1], c[1] + s * u[1] + t * u[0]);
    let base = to - head_len;
    let shaft = vec![at(from, 0.0), at(base, 0.0)];
    let head = vec![at(to, 0.0), at(base, head_half), at(base, -head_half)];
    (shaft, head)
}

/// Decimals of the optimization numbers in a caption (f, cond, σmax, gap).
const CAPTION_DECIMALS: usize = 4;

/// Caption lines: the geometry, the optimization numbers that are given, then `extra`.
fn caption_lines(f: &Formation, caption: &Caption) -> Vec<String> {
    let mut lines = vec![format!(
        "n = {} modules · d = {} m · R = {} m",
        f.modules.len(),
        fmt_num(f.module_diameter),
        fmt_num(f.wheel_radius)
    )];
    // One precision for every optimization number: CAPTION_DECIMALS decimals.
    let num = |v: f64| {
        if v.is_finite() {
            format!("{v:.CAPTION_DECIMALS$}")
        } else {
            fmt_num(v)
        }
    };
    let mut parts = Vec::new();
    if let Some(v) = caption.objective {
        parts.push(format!("objective f = {}", num(v)));
    }
    if let Some(v) = caption.cond {
        parts.push(format!("cond(M) = {}", num(v)));
    }
    if let Some(v) = caption.sigma_max {
        parts.push(format!("σmax = {} 1/m", num(v)));
    }
    if let Some(v) = caption.gap {
        parts.push(format!("gap f − LB = {}", num(v)));
    }
    if !parts.is_empty() {
        lines.push(parts.join(" · "));
    }
    lines.extend(
        caption
            .extra
            .iter()
            .flat_map(|s| s.lines().map(str::to_string)),
    );
    lines
}

/// A number with about six significant digits; scientific notation when very large or small.
pub(crate) fn fmt_num(v: f64) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 {
            "∞".into()
        } else {
            "−∞".into()
        };
    }
    if v == 0.0 {
        return "0".into();
    }
    let a = v.abs();
    if !(1e-3..1e6).contains(&a) {
        return format!("{v:.3e}");
    }
    let decimals = (5 - a.log10().floor() as i32).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// Decimals needed to print ticks spaced at least `step` metres apart.
pub(crate) fn tick_decimals(step: f64) -> usize {
    if !(step.is_finite() && step > 0.0) {
        return 2;
    }
    (-step.log10()).ceil().clamp(0.0, 9.0) as usize
}

pub(crate) fn fmt_tick(v: f64, decimals: usize) -> String {
    let s = format!("{v:.decimals$}");
    match s.strip_prefix('-') {
        Some(rest) if rest.chars().all(|c| c == '0' || c == '.') => rest.to_string(),
        _ => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::families;

    #[test]
    fn contour_has_inradius_d_over_2_and_faces_every_15_degrees() {
        let d = 0.1;
        let pts = contour([1.0, 2.0], d);
        assert_eq!(pts.len(), 24);
        for k in 0..24 {
            let (a, b) = (pts[k], pts[(k + 1) % 24]);
            let mid = ((a.0 + b.0) / 2.0 - 1.0, (a.1 + b.1) / 2.0 - 2.0);
            let dist = mid.0.hypot(mid.1);
            assert!((dist - d / 2.0).abs() < 1e-12, "face {k} at {dist}");
            let ang = mid.1.atan2(mid.0);
            let want = (k as f64 * 15.0 + 15.0).to_radians();
            let off = (ang - want).sin().atan2((ang - want).cos());
            assert!(off.abs() < 1e-9, "face {k} centred at {ang} rad");
        }
        // Face 23 (between vertices 23 and 0) is centred on +x, where a dock at 0° touches.
        let (a, b) = (pts[23], pts[0]);
        assert!(((a.1 + b.1) / 2.0 - 2.0).abs() < 1e-12);
    }

    #[test]
    fn axes_have_equal_scale_and_cover_everything() {
        super::super::ensure_font().unwrap();
        for f in [
            families::grid(2, 3).unwrap(),
            families::line(12).unwrap(),
            families::ring(6).unwrap(),
            families::hexdisc(2).unwrap(),
        ] {
            let fig = Figure::new(&f, &Caption::default()).unwrap();
            let (pw, ph) = fig.plot_area();
            let sx = pw as f64 / (fig.x_range.1 - fig.x_range.0);
            let sy = ph as f64 / (fig.y_range.1 - fig.y_range.0);
            assert!(
                (sx / sy - 1.0).abs() < 1e-9,
                "{}: {sx} vs {sy} px/m",
                f.name
            );
            assert!((sx / fig.scale - 1.0).abs() < 1e-9);
            let r = contour_circumradius(f.module_diameter);
            for m in &f.modules {
                assert!(
                    m.x - r > fig.x_range.0 && m.x + r < fig.x_range.1,
                    "{}",
                    f.name
                );
                assert!(
                    m.y - r > fig.y_range.0 && m.y + r < fig.y_range.1,
                    "{}",
                    f.name
                );
            }
        }
    }

    #[test]
    fn numbers_are_formatted_compactly() {
        assert_eq!(fmt_num(22963.47), "22963.5");
        assert_eq!(fmt_num(1.5), "1.5");
        assert_eq!(fmt_num(0.012), "0.012");
        assert_eq!(fmt_num(0.0), "0");
        assert_eq!(fmt_num(2.5e-9), "2.500e-9");
        assert_eq!(fmt_num(f64::INFINITY), "∞");
        assert_eq!(fmt_tick(-0.0001, 2), "0.00");
        assert_eq!(fmt_tick(-0.25, 2), "-0.25");
        assert_eq!(tick_decimals(0.05), 2);
        assert_eq!(tick_decimals(0.2), 1);
    }

    #[test]
    fn caption_skips_missing_numbers() {
        let f = families::ring(6).unwrap();
        let c = Caption {
            cond: Some(1.0),
            extra: vec!["a\nb".into()],
            ..Caption::default()
        };
        let lines = caption_lines(&f, &c);
        assert_eq!(lines.len(), 4, "{lines:?}");
        assert_eq!(lines[1], "cond(M) = 1.0000");
        assert_eq!(&lines[2..], ["a", "b"]);
    }
}
