//! The sweep figure: objective − n/(2R²) (the cond part plus the gap above the energy floor)
//! against n, every formation a small dot, the best per n highlighted and joined.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use plotters::style::text_anchor::{HPos, Pos, VPos};

use crate::plot::drawing::{centred_title, equal_ranges, wheel_axle, Chart};
use crate::plot::series::module_outline;
use crate::plot::{PlotError, Render};

fn draw_err<E: std::fmt::Debug>(e: E) -> PlotError {
    PlotError::Draw(format!("{e:?}"))
}

/// Draws `points` (n, objective − n/(2R²), name) to `path` (.svg or .png, by extension).
pub fn draw(points: &[(usize, f64, String)], path: &Path) -> Result<(), PlotError> {
    crate::plot::save(&ObjectivePlot { points }, path)
}

struct ObjectivePlot<'a> {
    points: &'a [(usize, f64, String)],
}

impl Render for ObjectivePlot<'_> {
    fn size(&self) -> (u32, u32) {
        (900, 600)
    }
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        render(self.points, root)
    }
}

/// Best (lowest) point per n, in increasing n; ties keep the first.
pub fn best_per_n(points: &[(usize, f64, String)]) -> Vec<(usize, f64, String)> {
    let mut best: std::collections::BTreeMap<usize, (f64, String)> = Default::default();
    for (n, y, name) in points {
        if !y.is_finite() {
            continue;
        }
        let e = best.entry(*n).or_insert((*y, name.clone()));
        if *y < e.0 {
            *e = (*y, name.clone());
        }
    }
    best.into_iter().map(|(n, (y, s))| (n, y, s)).collect()
}

fn render<DB: DrawingBackend>(
    points: &[(usize, f64, String)],
    root: &DrawingArea<DB, plotters::coord::Shift>,
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(draw_err)?;
    let finite: Vec<&(usize, f64, String)> = points.iter().filter(|p| p.1.is_finite()).collect();
    let (nmin, nmax) = finite
        .iter()
        .fold((usize::MAX, 0), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (nmin, nmax) = if finite.is_empty() {
        (3, 4)
    } else {
        (nmin, nmax)
    };
    let ymax = finite.iter().map(|p| p.1).fold(0.0f64, f64::max);
    let ymin = finite.iter().map(|p| p.1).fold(ymax, f64::min).min(0.0);
    let ymax = if ymax > ymin { ymax * 1.05 } else { ymin + 1.0 };
    let mut chart = ChartBuilder::on(root)
        .caption(
            "sweep: objective − n/(2R²) (cond part + gap above the floor)",
            ("sans-serif", 20),
        )
        .margin(15)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d((nmin as f64 - 0.5)..(nmax as f64 + 1.3), ymin..ymax)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("n (modules)")
        .x_labels(nmax - nmin + 3)
        .x_label_formatter(&|x| {
            if (x - x.round()).abs() < 1e-9 && *x >= nmin as f64 && *x <= nmax as f64 {
                format!("{x:.0}")
            } else {
                String::new()
            }
        })
        .y_desc("f − n/(2R²)")
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(draw_err)?;
    let grey = RGBColor(150, 150, 150);
    chart
        .draw_series(
            finite
                .iter()
                .map(|p| Circle::new((p.0 as f64, p.1), 2, grey.filled())),
        )
        .map_err(draw_err)?
        .label("every formation")
        .legend(move |(x, y)| Circle::new((x, y), 3, grey.filled()));
    let best = best_per_n(points);
    chart
        .draw_series(LineSeries::new(
            best.iter().map(|b| (b.0 as f64, b.1)),
            RED.stroke_width(1),
        ))
        .map_err(draw_err)?;
    chart
        .draw_series(
            best.iter()
                .map(|b| Circle::new((b.0 as f64, b.1), 5, RED.filled())),
        )
        .map_err(draw_err)?
        .label("best per n")
        .legend(|(x, y)| Circle::new((x, y), 5, RED.filled()));
    chart
        .draw_series(best.iter().map(|b| {
            Text::new(
                b.2.clone(),
                (b.0 as f64 + 0.08, b.1),
                ("sans-serif", 11).into_font().color(&RED),
            )
        }))
        .map_err(draw_err)?;
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .label_font(("sans-serif", 14))
        .draw()
        .map_err(draw_err)?;
    Ok(())
}

/// One panel of the best-shapes figure.
#[derive(Debug, Clone)]
pub struct Shape {
    /// Panel title.
    pub title: String,
    /// Module centers, metres.
    pub positions: Vec<[f64; 2]>,
    /// Wheel headings, radians.
    pub headings: Vec<f64>,
    /// Docked center distance, metres.
    pub diameter: f64,
}

/// Draws small multiples of `shapes` to `path`: modules to one shared scale (with a scale bar of
/// one module diameter in every panel), wheel headings as arrows.
pub fn draw_shapes(shapes: &[Shape], path: &Path) -> Result<(), PlotError> {
    let cols = shapes.len().clamp(1, 4);
    let rows = shapes.len().div_ceil(cols).max(1);
    crate::plot::save(&ShapesPlot { shapes, rows, cols }, path)
}

struct ShapesPlot<'a> {
    shapes: &'a [Shape],
    rows: usize,
    cols: usize,
}

impl Render for ShapesPlot<'_> {
    fn size(&self) -> (u32, u32) {
        (300 * self.cols as u32, 300 * self.rows as u32)
    }
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        render_shapes(self.shapes, self.rows, self.cols, root)
    }
}

/// Half-width (m) of the square every best-shape panel shows: the largest shape's extent from
/// its centroid plus 0.6 d, so that all panels share one scale.
fn shared_half_width(shapes: &[Shape]) -> f64 {
    shapes
        .iter()
        .map(|shape| {
            let c = centroid(&shape.positions);
            let reach = shape
                .positions
                .iter()
                .map(|p| (p[0] - c[0]).abs().max((p[1] - c[1]).abs()))
                .fold(0.0f64, f64::max);
            reach + 0.6 * shape.diameter
        })
        .fold(0.0f64, f64::max)
        .max(1e-3)
}

fn centroid(positions: &[[f64; 2]]) -> [f64; 2] {
    let n = positions.len().max(1) as f64;
    [
        positions.iter().map(|p| p[0]).sum::<f64>() / n,
        positions.iter().map(|p| p[1]).sum::<f64>() / n,
    ]
}

/// Height of a best-shape panel's title band, pixels.
const SHAPE_TITLE: u32 = 22;
/// Margin around a best-shape panel's drawing, pixels.
const SHAPE_MARGIN: u32 = 8;

fn render_shapes<DB: DrawingBackend>(
    shapes: &[Shape],
    rows: usize,
    cols: usize,
    root: &DrawingArea<DB, plotters::coord::Shift>,
) -> Result<(), PlotError> {
    root.fill(&WHITE).map_err(draw_err)?;
    let panels = root.split_evenly((rows, cols));
    let half = shared_half_width(shapes);
    for (shape, area) in shapes.iter().zip(panels.iter()) {
        let (title, body) = area.split_vertically(SHAPE_TITLE);
        let (w, h) = body.dim_in_pixel();
        centred_title(&title, &shape.title, 13.0)?;
        let px = (
            w.saturating_sub(2 * SHAPE_MARGIN),
            h.saturating_sub(2 * SHAPE_MARGIN),
        );
        let (xr, yr) = equal_ranges(px, centroid(&shape.positions), [half, half]);
        let mut chart = ChartBuilder::on(&body)
            .margin(SHAPE_MARGIN)
            .build_cartesian_2d(xr.0..xr.1, yr.0..yr.1)
            .map_err(draw_err)?;
        draw_shape(&mut chart, shape, px.0 as f64 / (xr.1 - xr.0))?;
        scale_bar(&mut chart, xr, yr, shape.diameter)?;
    }
    Ok(())
}

/// One shape: module contours to scale and wheel headings as arrows (the convention of `plot`);
/// `px_per_m` is the shared scale.
fn draw_shape<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    shape: &Shape,
    px_per_m: f64,
) -> Result<(), PlotError> {
    let d = shape.diameter;
    let blue = RGBColor(60, 90, 170);
    for p in &shape.positions {
        let contour = module_outline((p[0], p[1]), d, 0.0);
        chart
            .draw_series(std::iter::once(Polygon::new(
                contour.clone(),
                RGBColor(225, 230, 240).filled(),
            )))
            .map_err(draw_err)?;
        let mut closed = contour;
        closed.push(closed[0]);
        chart
            .draw_series(std::iter::once(PathElement::new(closed, blue)))
            .map_err(draw_err)?;
    }
    for (p, t) in shape.positions.iter().zip(&shape.headings) {
        wheel_axle(chart, *p, *t, d, d * px_per_m)?;
    }
    Ok(())
}

/// A scale bar one module diameter `d` long (m) in the lower left corner of the view, labelled.
fn scale_bar<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    xr: (f64, f64),
    yr: (f64, f64),
    d: f64,
) -> Result<(), PlotError> {
    let x0 = xr.0 + 0.05 * (xr.1 - xr.0);
    let y0 = yr.0 + 0.05 * (yr.1 - yr.0);
    let tick = 0.015 * (yr.1 - yr.0);
    chart
        .draw_series(std::iter::once(PathElement::new(
            vec![(x0, y0 + tick), (x0, y0), (x0 + d, y0), (x0 + d, y0 + tick)],
            BLACK.stroke_width(2),
        )))
        .map_err(draw_err)?;
    chart
        .draw_series(std::iter::once(Text::new(
            format!("{} m", crate::plot::drawing::fmt_num(d)),
            (x0 + d + 0.02 * (xr.1 - xr.0), y0),
            ("sans-serif", 12)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Center)),
        )))
        .map_err(draw_err)?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shape(title: &str, positions: Vec<[f64; 2]>) -> Shape {
        let headings = vec![0.3; positions.len()];
        Shape {
            title: title.into(),
            positions,
            headings,
            diameter: 0.1,
        }
    }

    #[test]
    fn best_shapes_share_one_scale_and_carry_a_scale_bar_and_arrows() {
        let small = shape("n = 3", vec![[0.0, 0.0], [0.1, 0.0], [0.05, 0.0866]]);
        let long = shape("n = 6", (0..6).map(|k| [0.1 * k as f64, 0.0]).collect());
        // The line reaches 0.25 m from its centroid: every panel shows ±(0.25 + 0.06) m.
        let half = shared_half_width(&[small.clone(), long.clone()]);
        assert!((half - 0.31).abs() < 1e-12, "{half}");
        assert_eq!(shared_half_width(&[long.clone(), small.clone()]), half);
        let shapes = [small, long];
        let svg = crate::plot::svg_string(&ShapesPlot {
            shapes: &shapes,
            rows: 1,
            cols: 2,
        })
        .unwrap();
        assert_eq!(svg.matches("0.1 m").count(), 2, "a scale bar per panel");
        assert_eq!(
            svg.matches(r##"fill="#D94801""##).count(),
            18,
            "a double-headed line (two heads) per module"
        );
    }
}
