//! Line charts in a grid of panels: time series, XY paths with equal axes, outlines of the
//! structure at a few instants. Used by `simulate`, `compare`, `optimize`'s energy panel and the
//! module/aggregation figures.

use std::path::Path;

use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::element::ComposedElement;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use super::drawing::text_style;

use super::{PlotError, Render};

fn draw_err<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError::Draw(format!("{e:?}"))
}

/// Ten distinguishable colours (the Tableau palette).
pub const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Colour `k` of [`PALETTE`], cycling.
pub fn colour(k: usize) -> RGBColor {
    PALETTE[k % PALETTE.len()]
}

/// Ten qualitative colours for one line per module (no two alike even as thin lines, none pale
/// on white; no grey, which marks references): Tableau's without brown and grey, plus black and navy.
const DISTINCT: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
    RGBColor(227, 119, 194),
    RGBColor(188, 189, 34),
    RGBColor(0, 0, 0),
    RGBColor(0, 0, 128),
];

/// Colour `k` of `n` distinct ones (one per module or wheel): [`DISTINCT`] for n ≤ 10, else `n`
/// hues evenly spaced around the colour wheel.
pub fn distinct(k: usize, n: usize) -> RGBColor {
    if n <= DISTINCT.len() {
        return DISTINCT[k % DISTINCT.len()];
    }
    let (r, g, b) = HSLColor((k % n) as f64 / n as f64, 0.8, 0.42).rgb();
    RGBColor(r, g, b)
}

/// Shape of the point markers on a series.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MarkerShape {
    /// A filled circle.
    Circle,
    /// A filled triangle.
    Triangle,
    /// A cross.
    Cross,
    /// An open square.
    Square,
}

impl MarkerShape {
    /// Shape `k` of the four, cycling.
    pub fn nth(k: usize) -> MarkerShape {
        [
            MarkerShape::Circle,
            MarkerShape::Triangle,
            MarkerShape::Cross,
            MarkerShape::Square,
        ][k % 4]
    }
}

/// Point markers on a series: one every `every` points, the first at index `phase`, so that
/// curves lying on each other stay distinguishable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Markers {
    /// Marker shape.
    pub shape: MarkerShape,
    /// Points between two markers (≥ 1).
    pub every: usize,
    /// Index of the first marked point.
    pub phase: usize,
}

/// One line of a panel.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label (empty: not in the legend).
    pub label: String,
    /// Points (x, y) in the panel's units.
    pub points: Vec<(f64, f64)>,
    /// Line colour.
    pub colour: RGBColor,
    /// Dashed (references) or solid (actual).
    pub dashed: bool,
    /// Stroke width, pixels.
    pub width: u32,
    /// Point markers along the line (none: a plain line).
    pub markers: Option<Markers>,
}

impl Series {
    /// A solid line of width 2.
    pub fn solid(label: impl Into<String>, points: Vec<(f64, f64)>, colour: RGBColor) -> Series {
        Series {
            label: label.into(),
            points,
            colour,
            dashed: false,
            width: 2,
            markers: None,
        }
    }

    /// A dashed line of width 2.
    pub fn dashed(label: impl Into<String>, points: Vec<(f64, f64)>, colour: RGBColor) -> Series {
        Series {
            dashed: true,
            ..Series::solid(label, points, colour)
        }
    }
}

/// One chart: lines, optional closed outlines (e.g. module contours), labels.
#[derive(Debug, Clone, Default)]
pub struct Panel {
    /// Title above the chart.
    pub title: String,
    /// X axis label, with units.
    pub x_label: String,
    /// Y axis label, with units.
    pub y_label: String,
    /// The lines.
    pub series: Vec<Series>,
    /// Closed polygons drawn thin (structure outlines), with their colour.
    pub outlines: Vec<(Vec<(f64, f64)>, RGBColor)>,
    /// Same scale on both axes (XY paths).
    pub equal_axes: bool,
    /// A fixed y range (low, high) in the panel's units instead of the data range.
    pub y_range: Option<(f64, f64)>,
    /// A fixed x range (low, high) instead of the data range.
    pub x_range: Option<(f64, f64)>,
    /// Labelled x ticks at exactly these values (e.g. directions 0, 90, 180, 270, 360) instead of
    /// the automatic ones.
    pub x_ticks: Option<Vec<f64>>,
}

/// Font sizes of a panel, pixels: title, axis names, tick labels and legend.
const PANEL_TITLE_FONT: u32 = 18;
const AXIS_DESC_FONT: u32 = 16;
const TICK_FONT: u32 = 15;
const LEGEND_FONT: u32 = 14;
/// Height of one legend row, pixels.
const LEGEND_ROW: i32 = 20;

/// A figure: a title and panels in a grid (row-major).
#[derive(Debug, Clone)]
pub struct Grid {
    /// Figure title.
    pub title: String,
    /// Number of columns.
    pub cols: usize,
    /// Size of one panel, pixels.
    pub panel_size: (u32, u32),
    /// The panels.
    pub panels: Vec<Panel>,
}

impl Grid {
    /// Writes the figure to `path` (.svg or .png by extension), atomically.
    pub fn save(&self, path: &Path) -> Result<(), PlotError> {
        super::save(self, path)
    }

    /// The figure as an SVG string.
    pub fn svg(&self) -> Result<String, PlotError> {
        super::svg_string(self)
    }

    fn rows(&self) -> usize {
        self.panels.len().div_ceil(self.cols.max(1)).max(1)
    }
}

impl Render for Grid {
    fn size(&self) -> (u32, u32) {
        let cols = self.cols.max(1) as u32;
        (
            self.panel_size.0 * cols,
            self.panel_size.1 * self.rows() as u32 + 40,
        )
    }

    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        root.fill(&WHITE).map_err(draw_err)?;
        let root = root
            .titled(&self.title, ("sans-serif", 24))
            .map_err(draw_err)?;
        let areas = root.split_evenly((self.rows(), self.cols.max(1)));
        for (panel, area) in self.panels.iter().zip(areas.iter()) {
            draw_panel(panel, area)?;
        }
        Ok(())
    }
}

/// Data range over every series and outline, padded by 5 % (and never empty).
fn bounds(panel: &Panel) -> ((f64, f64), (f64, f64)) {
    let mut x = (f64::INFINITY, f64::NEG_INFINITY);
    let mut y = (f64::INFINITY, f64::NEG_INFINITY);
    let pts = panel
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .chain(panel.outlines.iter().flat_map(|o| o.0.iter()));
    for &(a, b) in pts {
        if a.is_finite() && b.is_finite() {
            x = (x.0.min(a), x.1.max(a));
            y = (y.0.min(b), y.1.max(b));
        }
    }
    let fix = |r: (f64, f64)| {
        if !r.0.is_finite() {
            return (0.0, 1.0);
        }
        let span = r.1 - r.0;
        let pad = if span > 0.0 {
            0.05 * span
        } else {
            0.5 * r.0.abs().max(1e-6)
        };
        (r.0 - pad, r.1 + pad)
    };
    (fix(x), fix(y))
}

fn draw_panel<DB: DrawingBackend>(
    panel: &Panel,
    area: &DrawingArea<DB, Shift>,
) -> Result<(), PlotError> {
    let (mut xr, mut yr) = bounds(panel);
    if let Some(r) = panel.y_range {
        yr = r;
    }
    if let Some(r) = panel.x_range {
        xr = r;
    }
    // The legend gets a column of its own right of the chart, so it never covers the data.
    let labelled: Vec<&Series> = panel
        .series
        .iter()
        .filter(|s| !s.label.is_empty())
        .collect();
    let (w, _) = area.dim_in_pixel();
    let legend_w = legend_width(&labelled)?.min(w / 2);
    let (area, legend_area) = area.split_horizontally(w - legend_w);
    let (label_x, label_y) = (50u32, 80u32);
    if panel.equal_axes {
        let (w, h) = area.dim_in_pixel();
        let pw = (w.saturating_sub(label_y + 25)).max(10) as f64;
        let ph = (h.saturating_sub(label_x + 45)).max(10) as f64;
        let (sx, sy) = ((xr.1 - xr.0) / pw, (yr.1 - yr.0) / ph);
        let s = sx.max(sy);
        let (cx, cy) = (0.5 * (xr.0 + xr.1), 0.5 * (yr.0 + yr.1));
        xr = (cx - 0.5 * s * pw, cx + 0.5 * s * pw);
        yr = (cy - 0.5 * s * ph, cy + 0.5 * s * ph);
    }
    let mut chart = ChartBuilder::on(&area)
        .caption(&panel.title, ("sans-serif", PANEL_TITLE_FONT))
        .margin(10)
        .x_label_area_size(label_x)
        .y_label_area_size(label_y)
        .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
        .map_err(draw_err)?;
    let (dx, dy) = (tick_step_decimals(xr), tick_step_decimals(yr));
    let fx = move |v: &f64| super::drawing::fmt_tick(*v, dx);
    let fy = move |v: &f64| super::drawing::fmt_tick(*v, dy);
    chart
        .configure_mesh()
        .x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .x_labels(if panel.x_ticks.is_some() { 0 } else { TICKS })
        .y_labels(TICKS)
        .x_label_formatter(&fx)
        .y_label_formatter(&fy)
        .label_style(("sans-serif", TICK_FONT))
        .axis_desc_style(("sans-serif", AXIS_DESC_FONT))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(draw_err)?;
    if let Some(ticks) = &panel.x_ticks {
        fixed_x_ticks(&mut chart, ticks, yr, dx)?;
    }
    for (outline, c) in &panel.outlines {
        let mut closed = outline.clone();
        if let Some(&first) = outline.first() {
            closed.push(first);
        }
        chart
            .draw_series(LineSeries::new(closed, c.mix(0.6).stroke_width(1)))
            .map_err(draw_err)?;
    }
    draw_lines(&mut chart, &panel.series)?;
    draw_legend(&legend_area, &labelled)
}

/// Tick labels per axis (at most).
const TICKS: usize = 6;

/// Decimals for the tick labels of an axis over `range`: those of its (1, 2, 5)·10^k step.
fn tick_step_decimals(range: (f64, f64)) -> usize {
    let raw = (range.1 - range.0) / TICKS as f64;
    if !(raw.is_finite() && raw > 0.0) {
        return 1;
    }
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * mag);
    super::drawing::tick_decimals(step)
}

/// Grid lines and labels at exactly `ticks` (x values) along the bottom of the chart.
fn fixed_x_ticks<DB: DrawingBackend>(
    chart: &mut ChartContext<'_, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    ticks: &[f64],
    yr: (f64, f64),
    decimals: usize,
) -> Result<(), PlotError> {
    let grid = RGBColor(220, 220, 220).stroke_width(1);
    chart
        .draw_series(
            ticks
                .iter()
                .map(|&x| PathElement::new(vec![(x, yr.0), (x, yr.1)], grid)),
        )
        .map_err(draw_err)?;
    let style = text_style(TICK_FONT as f64, HPos::Center, VPos::Top);
    chart
        .draw_series(ticks.iter().map(|&x| {
            EmptyElement::at((x, yr.0))
                + Text::new(super::drawing::fmt_tick(x, decimals), (0, 8), style.clone())
        }))
        .map_err(draw_err)?;
    Ok(())
}

/// Width of the legend column for `labelled` series: sample, gap, longest label, pixels (0 if none).
fn legend_width(labelled: &[&Series]) -> Result<u32, PlotError> {
    let font = FontDesc::new(FontFamily::SansSerif, LEGEND_FONT as f64, FontStyle::Normal);
    let mut widest = 0;
    for s in labelled {
        let (w, _) = font
            .box_size(&s.label)
            .map_err(|e| PlotError::Draw(e.to_string()))?;
        widest = widest.max(w);
    }
    Ok(if labelled.is_empty() { 0 } else { widest + 52 })
}

/// The legend of `labelled` in its own column: one row per series, a line sample (dashed or
/// solid, with the series' marker) and the label, from just below the panel title.
fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    labelled: &[&Series],
) -> Result<(), PlotError> {
    let style = text_style(LEGEND_FONT as f64, HPos::Left, VPos::Center);
    for (k, s) in labelled.iter().enumerate() {
        let y = 44 + k as i32 * LEGEND_ROW;
        let line = s.colour.stroke_width(s.width);
        if s.dashed {
            for x in [2, 14] {
                area.draw(&PathElement::new(vec![(x, y), (x + 8, y)], line))
                    .map_err(draw_err)?;
            }
        } else {
            area.draw(&PathElement::new(vec![(2, y), (26, y)], line))
                .map_err(draw_err)?;
        }
        area.draw(&marker_element(
            (14, y),
            s.markers.map(|m| m.shape),
            s.colour,
        ))
        .map_err(draw_err)?;
        area.draw(&Text::new(s.label.clone(), (34, y), style.clone()))
            .map_err(draw_err)?;
    }
    Ok(())
}

/// Draws `series` (lines, dashes, markers) on `chart`; the legend is drawn beside it.
fn draw_lines<'a, DB: DrawingBackend + 'a>(
    chart: &mut ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
    series: &[Series],
) -> Result<(), PlotError> {
    for s in series {
        let style = s.colour.stroke_width(s.width);
        if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(s.points.iter().copied(), 8, 5, style))
                .map_err(draw_err)?;
        } else {
            chart
                .draw_series(LineSeries::new(s.points.iter().copied(), style))
                .map_err(draw_err)?;
        }
        if let Some(m) = s.markers {
            let every = m.every.max(1);
            let marked = s
                .points
                .iter()
                .skip(m.phase % every)
                .step_by(every)
                .map(|&p| marker_element(p, Some(m.shape), s.colour));
            chart.draw_series(marked).map_err(draw_err)?;
        }
    }
    Ok(())
}

/// The outline of a marker of `shape` in pixels around its centre (y down), about 9 px across.
fn marker_polygon(shape: MarkerShape) -> Vec<(i32, i32)> {
    match shape {
        MarkerShape::Circle => (0..8)
            .map(|k| {
                let a = (k as f64 + 0.5) * std::f64::consts::FRAC_PI_4;
                (
                    (4.5 * a.cos()).round() as i32,
                    (4.5 * a.sin()).round() as i32,
                )
            })
            .collect(),
        MarkerShape::Triangle => vec![(0, -5), (5, 4), (-5, 4)],
        MarkerShape::Square => vec![(-4, -4), (4, -4), (4, 4), (-4, 4)],
        MarkerShape::Cross => vec![
            (-1, -5),
            (1, -5),
            (1, -1),
            (5, -1),
            (5, 1),
            (1, 1),
            (1, 5),
            (-1, 5),
            (-1, 1),
            (-5, 1),
            (-5, -1),
            (-1, -1),
        ],
    }
}

/// A marker element: an anchor at a data point and polygons in pixels around it.
type Marker<C, DB> = ComposedElement<C, DB, Polygon<(i32, i32)>, Polygon<(i32, i32)>>;

/// A filled marker of `shape` (none: an invisible one) in `colour` centred at `at`.
fn marker_element<C, DB: DrawingBackend>(
    at: C,
    shape: Option<MarkerShape>,
    colour: RGBColor,
) -> Marker<C, DB> {
    let (pts, style) = match shape {
        Some(m) => (marker_polygon(m), colour.filled()),
        None => (vec![(0, 0)], colour.mix(0.0).filled()),
    };
    // An empty element composed with one polygon is not nameable outside plotters; with two it is.
    let anchor = Polygon::new(vec![(0, 0)], colour.mix(0.0).filled());
    EmptyElement::at(at) + anchor + Polygon::new(pts, style)
}

/// The 24-gon contour (face-to-face diameter `d`, metres) of a module centred at `c`, rotated by `psi`.
pub fn module_outline(c: (f64, f64), d: f64, psi: f64) -> Vec<(f64, f64)> {
    // Circumradius of a regular 24-gon with inradius d/2.
    let r = 0.5 * d / (std::f64::consts::PI / 24.0).cos();
    (0..24)
        .map(|k| {
            let a = psi + std::f64::consts::PI / 24.0 + k as f64 * std::f64::consts::TAU / 24.0;
            (c.0 + r * a.cos(), c.1 + r * a.sin())
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn grid() -> Grid {
        let t: Vec<f64> = (0..50).map(|k| k as f64 * 0.1).collect();
        Grid {
            title: "test figure".into(),
            cols: 2,
            panel_size: (400, 300),
            panels: vec![
                Panel {
                    title: "path".into(),
                    x_label: "x (m)".into(),
                    y_label: "y (m)".into(),
                    series: vec![
                        Series::dashed(
                            "reference",
                            t.iter().map(|&s| (s.cos(), s.sin())).collect(),
                            colour(0),
                        ),
                        Series::solid(
                            "actual",
                            t.iter().map(|&s| (s.cos(), 0.9 * s.sin())).collect(),
                            colour(1),
                        ),
                    ],
                    outlines: vec![(module_outline((0.0, 0.0), 0.1, 0.0), colour(7))],
                    equal_axes: true,
                    ..Panel::default()
                },
                Panel {
                    title: "flat".into(),
                    x_label: "t (s)".into(),
                    y_label: "e (mm)".into(),
                    series: vec![Series::solid(
                        "",
                        t.iter().map(|&s| (s, 0.0)).collect(),
                        colour(2),
                    )],
                    ..Panel::default()
                },
                Panel::default(),
            ],
        }
    }

    #[test]
    fn grid_renders_titles_labels_and_legend_to_svg() {
        let svg = grid().svg().unwrap();
        for needle in [
            "test figure",
            "path",
            "x (m)",
            "reference",
            "actual",
            "e (mm)",
        ] {
            assert!(svg.contains(needle), "missing {needle}");
        }
        // 3 panels in 2 columns: 2 rows.
        assert_eq!(grid().size(), (800, 640));
    }

    #[test]
    fn markers_are_drawn_every_k_points_and_in_the_legend() {
        let pts: Vec<(f64, f64)> = (0..40).map(|k| (k as f64, 1.0)).collect();
        let count = |markers: Option<Markers>| {
            let g = Grid {
                title: "m".into(),
                cols: 1,
                panel_size: (400, 300),
                panels: vec![Panel {
                    series: vec![Series {
                        markers,
                        ..Series::solid("s", pts.clone(), colour(0))
                    }],
                    y_range: Some((0.0, 2.0)),
                    ..Panel::default()
                }],
            };
            g.svg().unwrap().matches("<polygon").count()
        };
        let plain = count(None);
        let every = |k| {
            Some(Markers {
                shape: MarkerShape::nth(1),
                every: k,
                phase: 0,
            })
        };
        // 40 points every 10: 4 markers, plus one in the legend.
        assert_eq!(count(every(10)) - plain, 4 + 1);
        assert_eq!(count(every(5)) - plain, 8 + 1);
    }

    #[test]
    fn grid_writes_png() {
        let dir = std::env::temp_dir().join(format!("omniform-grid-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("g.png");
        grid().save(&p).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn outline_has_the_docked_diameter_between_faces() {
        let o = module_outline((1.0, 2.0), 0.1, 0.3);
        assert_eq!(o.len(), 24);
        // Midpoint of an edge is at distance d/2 from the centre.
        let m = ((o[0].0 + o[1].0) / 2.0 - 1.0, (o[0].1 + o[1].1) / 2.0 - 2.0);
        assert!((m.0.hypot(m.1) - 0.05).abs() < 1e-12);
    }
}
