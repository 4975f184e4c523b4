//! Figures of structure simulations: the `simulate` dashboard and the `compare` energy figure.

use plotters::style::RGBColor;

use super::series::{colour, distinct, module_outline, Grid, MarkerShape, Markers, Panel, Series};
use crate::kinematics::structure_to_world;
use crate::sim::compare::ConfigurationRow;
use crate::sim::energy_check::EnergyCheck;
use crate::sim::{SimTrace, Structure};

/// Outlines of every module of `structure` at the world pose `pose` (x, y, ψ).
fn structure_outlines(
    structure: &Structure,
    pose: [f64; 3],
    diameter: f64,
) -> Vec<Vec<(f64, f64)>> {
    structure
        .positions()
        .iter()
        .map(|r| {
            let w = structure_to_world(*r, pose[2]);
            module_outline((pose[0] + w[0], pose[1] + w[1]), diameter, pose[2])
        })
        .collect()
}

/// Each wheel's heading at the world pose `pose` (x, y, ψ): a segment of 0.7·d through the module
/// centre along θ_i + ψ (an axis: θ and θ + π are the same heading), in the formation figure's colour.
fn heading_axles(structure: &Structure, pose: [f64; 3], diameter: f64) -> Vec<Series> {
    let half = 0.35 * diameter;
    structure
        .positions()
        .iter()
        .zip(structure.headings())
        .map(|(r, theta)| {
            let w = structure_to_world(*r, pose[2]);
            let c = (pose[0] + w[0], pose[1] + w[1]);
            let (s, co) = (theta + pose[2]).sin_cos();
            let pts = vec![
                (c.0 - half * co, c.1 - half * s),
                (c.0 + half * co, c.1 + half * s),
            ];
            Series {
                width: 1,
                ..Series::solid("", pts, super::drawing::ARROW)
            }
        })
        .collect()
}

/// Every `stride`-th point of a trace column, so long runs stay light (≤ ~2,000 points).
fn stride(len: usize) -> usize {
    len.div_ceil(2000).max(1)
}

fn column(trace: &SimTrace, f: impl Fn(usize) -> f64) -> Vec<(f64, f64)> {
    let s = stride(trace.t.len());
    (0..trace.t.len())
        .step_by(s)
        .map(|k| (trace.t[k], f(k)))
        .collect()
}

/// Cumulative energy Σ Σω² Δt (rad²/s) against time.
pub fn cumulative_energy(trace: &SimTrace, dt: f64) -> Vec<(f64, f64)> {
    let s = stride(trace.t.len());
    let mut e = 0.0;
    let mut out = Vec::with_capacity(trace.t.len() / s + 2);
    for k in 0..trace.t.len() {
        if k % s == 0 {
            out.push((trace.t[k], e));
        }
        e += trace.power[k] * dt;
    }
    if let Some(&t) = trace.t.last() {
        out.push((t + dt, e));
    }
    out
}

/// The `simulate` dashboard: XY path (reference dashed, actual solid, structure at five instants,
/// equal axes), one error panel per DoF (x, y in mm, heading in deg), structure-frame twist, wheel
/// speeds with ±ω_max, Σω² against its bound σmax²‖V‖², cumulative energy.
pub fn simulation_grid(
    title: &str,
    structure: &Structure,
    trace: &SimTrace,
    dt: f64,
    diameter: f64,
    max_wheel_speed: f64,
) -> Grid {
    let path = path_panel(structure, trace, diameter);
    let [ex, ey, epsi] = error_panels(trace);
    let power = power_panel(structure, trace);
    let twist = twist_panel(trace);
    let wheels = wheel_panel(trace, max_wheel_speed);
    let energy = Panel {
        title: "cumulative energy Σ Σω² Δt".into(),
        x_label: "t (s)".into(),
        y_label: "E (rad²/s)".into(),
        series: vec![Series::solid("", cumulative_energy(trace, dt), colour(4))],
        ..Panel::default()
    };
    Grid {
        title: title.to_string(),
        cols: 4,
        panel_size: (460, 380),
        panels: vec![path, ex, ey, epsi, twist, wheels, power, energy],
    }
}

/// The XY path: reference dashed, actual solid, the structure's outline at five instants.
fn path_panel(structure: &Structure, trace: &SimTrace, diameter: f64) -> Panel {
    let s = stride(trace.t.len());
    let every = |f: &dyn Fn(usize) -> (f64, f64)| -> Vec<(f64, f64)> {
        (0..trace.t.len()).step_by(s).map(f).collect()
    };
    let mut path = Panel {
        title: "path (world frame)".into(),
        x_label: "x (m)".into(),
        y_label: "y (m)".into(),
        equal_axes: true,
        ..Panel::default()
    };
    let len = trace.t.len();
    if len > 0 {
        for j in 0..5 {
            let k = (j * (len - 1)) / 4;
            for o in structure_outlines(structure, trace.pose[k], diameter) {
                path.outlines.push((o, colour(7)));
            }
            path.series
                .extend(heading_axles(structure, trace.pose[k], diameter));
        }
    }
    // Actual first, so the dashed reference stays visible on top where they coincide.
    path.series.push(Series::solid(
        "actual",
        every(&|k| (trace.pose[k][0], trace.pose[k][1])),
        colour(3),
    ));
    path.series.push(Series::dashed(
        "reference",
        every(&|k| (trace.reference[k][0], trace.reference[k][1])),
        colour(0),
    ));
    path
}

/// One error panel per DoF, as in the paper's figures: x and y in mm, heading in deg.
fn error_panels(trace: &SimTrace) -> [Panel; 3] {
    let dof = |title: &str, label: &str, unit: &str, k: usize, scale: f64, c: usize| Panel {
        title: title.into(),
        x_label: "t (s)".into(),
        y_label: format!("{label} ({unit})"),
        // One line, named by the axis: no legend.
        series: vec![Series::solid(
            "",
            column(trace, |j| trace.error[j][k] * scale),
            colour(c),
        )],
        ..Panel::default()
    };
    let ex = dof("x error", "e_x", "mm", 0, 1e3, 0);
    let ey = dof("y error", "e_y", "mm", 1, 1e3, 1);
    let epsi = dof(
        "heading error",
        "e_ψ",
        "deg",
        2,
        180.0 / std::f64::consts::PI,
        2,
    );
    [ex, ey, epsi]
}

/// Σω² against its bound σmax²‖V‖².
fn power_panel(structure: &Structure, trace: &SimTrace) -> Panel {
    let s2 = structure.sigma_max_sq();
    Panel {
        title: "Σω² and its bound σmax²‖V‖²".into(),
        x_label: "t (s)".into(),
        y_label: "rad²/s²".into(),
        series: vec![
            Series::solid("Σω²", column(trace, |k| trace.power[k]), colour(4)),
            Series {
                width: 1,
                ..Series::dashed(
                    "σmax²‖V‖²",
                    column(trace, |k| {
                        let v = trace.twist[k];
                        s2 * (v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
                    }),
                    plotters::style::BLACK,
                )
            },
        ],
        ..Panel::default()
    }
}

/// The structure-frame twist V = M⁺Ω.
fn twist_panel(trace: &SimTrace) -> Panel {
    Panel {
        title: "twist V = M⁺Ω (structure frame)".into(),
        x_label: "t (s)".into(),
        y_label: "mm/s, mrad/s".into(),
        series: vec![
            Series::solid(
                "v_x (mm/s)",
                column(trace, |k| trace.twist[k][0] * 1e3),
                colour(0),
            ),
            Series::solid(
                "v_y (mm/s)",
                column(trace, |k| trace.twist[k][1] * 1e3),
                colour(1),
            ),
            Series::solid(
                "ψ̇ (mrad/s)",
                column(trace, |k| trace.twist[k][2] * 1e3),
                colour(2),
            ),
        ],
        ..Panel::default()
    }
}

/// Every wheel's speed with the ±ω_max limits.
fn wheel_panel(trace: &SimTrace, max_wheel_speed: f64) -> Panel {
    let mut wheels = Panel {
        title: "wheel speeds".into(),
        x_label: "t (s)".into(),
        y_label: "ω (rad/s)".into(),
        ..Panel::default()
    };
    for i in 0..trace.n {
        let label = if trace.n <= 8 {
            format!("ω{i}")
        } else {
            String::new()
        };
        wheels.series.push(Series {
            width: 1,
            ..Series::solid(
                label,
                column(trace, |k| trace.wheels_at(k)[i]),
                distinct(i, trace.n),
            )
        });
    }
    if let (Some(&t0), Some(&t1)) = (trace.t.first(), trace.t.last()) {
        for sign in [1.0, -1.0] {
            wheels.series.push(Series {
                width: 1,
                ..Series::dashed(
                    if sign > 0.0 { "±ω_max" } else { "" },
                    vec![(t0, sign * max_wheel_speed), (t1, sign * max_wheel_speed)],
                    plotters::style::BLACK,
                )
            });
        }
    }
    wheels
}

/// Relative spread (max − min) / max of the energy rate over directions at or below which a curve
/// is called isotropic and drawn flat: round-off in an isotropic translational block is ~1e-15
/// relative, and 1 ppm of the level is far below one pixel.
pub const ISOTROPY_TOLERANCE: f64 = 1e-6;

/// The level of `curve` (its largest y) when the spread of its y values is at most
/// [`ISOTROPY_TOLERANCE`] of it; `None` for an anisotropic or empty curve.
pub fn isotropic_level(curve: &[(f64, f64)]) -> Option<f64> {
    let (lo, hi) = curve
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
    (hi.is_finite() && lo.is_finite() && hi - lo <= ISOTROPY_TOLERANCE * hi.abs()).then_some(hi)
}

/// How row `k` of an energy figure is drawn: the reference (k = 0) wide and solid under the
/// others; the others thinner with markers (staggered so close curves stay distinguishable).
fn styled(series: Series, k: usize) -> Series {
    if k == 0 {
        return Series { width: 4, ..series };
    }
    let every = (series.points.len() / 12).max(1);
    Series {
        markers: Some(Markers {
            shape: MarkerShape::nth(k - 1),
            every,
            phase: (k * every) / 5,
        }),
        ..series
    }
}

/// Largest gap between two cumulative-energy curves, as a share of the reference's final energy,
/// at or below which the curves are said to coincide (and the panel is left out: it would show
/// nothing the legend does not).
pub const COINCIDE_FRACTION: f64 = 0.01;

/// Whether every curve stays within [`COINCIDE_FRACTION`] of the reference's final energy of the
/// first one (`curves[0]`), point by point.
fn curves_coincide(curves: &[Vec<(f64, f64)>]) -> bool {
    let Some(first) = curves.first() else {
        return false;
    };
    let scale = first.last().map_or(0.0, |p| p.1.abs());
    curves.len() > 1
        && curves[1..].iter().all(|c| {
            c.len() == first.len()
                && c.iter()
                    .zip(first)
                    .all(|(a, b)| (a.1 - b.1).abs() <= COINCIDE_FRACTION * scale)
        })
}

/// Panels for heading configurations: cumulative energy on the task (rows with a trace) and the
/// translation energy rate at unit speed against direction (the worst case is what the optimum
/// bounds), on an axis from 0 with ticks at 0, 90, 180, 270 and 360°. The first row is the
/// reference: a row with its headings (modulo π) is not drawn again, the title says so; when the
/// cumulative curves coincide (within [`COINCIDE_FRACTION`]) their panel is left out and the
/// energies go into the legend; an isotropic curve is drawn flat and the panel says so.
fn energy_grid(title: String, rows: &[(&ConfigurationRow, RGBColor)], dt: f64) -> Grid {
    let mut energy = Panel {
        title: "cumulative energy on the task".into(),
        x_label: "t (s)".into(),
        y_label: "E (rad²/s)".into(),
        ..Panel::default()
    };
    let mut sweep = Panel {
        title: "energy rate at unit speed vs direction".into(),
        x_label: "direction (deg, structure frame)".into(),
        y_label: "Σω² per (m/s)²".into(),
        x_range: Some((0.0, 360.0)),
        x_ticks: Some(vec![0.0, 90.0, 180.0, 270.0, 360.0]),
        ..Panel::default()
    };
    let reference = rows.first().map(|(r, _)| &r.configuration);
    let mut same_as_reference = Vec::new();
    let mut drawn: Vec<&(&ConfigurationRow, RGBColor)> = Vec::new();
    for (k, row) in rows.iter().enumerate() {
        let same = k > 0
            && reference.is_some_and(|r| {
                crate::sim::compare::same_headings(&r.headings, &row.0.configuration.headings)
            });
        if same {
            same_as_reference.push(row.0.configuration.name.clone());
        } else {
            drawn.push(row);
        }
    }
    let curves: Vec<Vec<(f64, f64)>> = drawn
        .iter()
        .filter_map(|(r, _)| r.trace.as_ref().map(|t| cumulative_energy(t, dt)))
        .collect();
    // One curve left, or curves on top of each other: the panel would repeat the legend.
    let single = curves.len() == 1;
    let coincide = single || curves_coincide(&curves);
    let (mut levels, mut top) = (Vec::new(), 0.0f64);
    for (k, &&(row, c)) in drawn.iter().enumerate() {
        let mut name = row.configuration.name.clone();
        if row.trace.is_some() && coincide {
            name.push_str(&format!(", task E = {:.1}", row.report.energy));
        }
        if let (Some(trace), false) = (&row.trace, coincide) {
            let label = format!("{name} (E = {:.1})", row.report.energy);
            let s = Series::solid(label, cumulative_energy(trace, dt), c);
            energy.series.push(styled(s, k));
        }
        let curve = direction_curve(&row.structure);
        top = curve.iter().fold(top, |m, p| m.max(p.1));
        let level = isotropic_level(&curve);
        levels.push(level);
        if level.is_some() {
            name.push_str(", isotropic");
        }
        sweep.series.push(styled(Series::solid(name, curve, c), k));
    }
    let flat: Option<Vec<f64>> = levels.into_iter().collect();
    if let Some(level) = flat.and_then(|l| l.into_iter().reduce(f64::max)) {
        sweep.title = format!("isotropic: Σω² = {level:.1} per (m/s)² in every direction");
        sweep.y_range = Some((0.0, 1.25 * level));
    } else {
        sweep.y_range = Some((0.0, 1.1 * top));
    }
    let mut title = title;
    if let (Some(r), false) = (reference, same_as_reference.is_empty()) {
        title.push_str(&format!(
            " — {} = {} (same headings mod π)",
            same_as_reference.join(", "),
            r.name
        ));
    }
    let mut panels = vec![sweep];
    if !energy.series.is_empty() {
        panels.insert(0, energy);
    } else if coincide && !single {
        title.push_str("; task energies E (rad²/s) within 1 %");
    }
    let panel_size = if panels.len() == 1 {
        (1100, 500)
    } else {
        (760, 480)
    };
    Grid {
        title,
        cols: panels.len(),
        panel_size,
        panels,
    }
}

/// The `compare` figure: [`energy_grid`] of every configuration, the one named "optimized" (if
/// any) as the reference.
pub fn comparison_grid(title: &str, rows: &[ConfigurationRow], dt: f64) -> Grid {
    let mut coloured: Vec<(&ConfigurationRow, RGBColor)> = rows
        .iter()
        .enumerate()
        .map(|(k, r)| (r, colour(k)))
        .collect();
    if let Some(k) = coloured
        .iter()
        .position(|(r, _)| r.configuration.name == "optimized")
    {
        let opt = coloured.remove(k);
        coloured.insert(0, opt);
    }
    energy_grid(title.to_string(), &coloured, dt)
}

/// The energy-check figure of `optimize`: [`energy_grid`] of the optimal headings and the baseline.
pub fn energy_check_grid(name: &str, check: &EnergyCheck) -> Grid {
    let rows: Vec<_> = std::iter::once((&check.optimal, colour(3)))
        .chain(check.baseline.as_ref().map(|b| (b, colour(0))))
        .collect();
    energy_grid(
        format!(
            "{name}: energy check ({}, {})",
            check.level.name(),
            check.trajectory.name()
        ),
        &rows,
        check.settings.dt,
    )
}

/// Σω² at unit translation speed for every whole degree 0..=360 (structure frame).
fn direction_curve(structure: &Structure) -> Vec<(f64, f64)> {
    (0..=360)
        .map(|deg| {
            let (s, c) = (deg as f64).to_radians().sin_cos();
            (
                deg as f64,
                crate::sim::energy::power(structure, [c, s, 0.0]),
            )
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::compare::{run_configuration, tangential, Configuration};
    use crate::sim::SimSettings;
    use crate::trajectory::Trajectory;

    /// The six-module ring of radius d = 0.1 m.
    fn ring() -> Vec<[f64; 2]> {
        (0..6)
            .map(|k| {
                let a = k as f64 * std::f64::consts::FRAC_PI_3;
                [0.1 * a.cos(), 0.1 * a.sin()]
            })
            .collect()
    }

    /// A 2 s run of `headings` on the six-module ring (radius d) as a comparison row.
    fn row(name: &str, headings: Vec<f64>) -> ConfigurationRow {
        let pos = ring();
        let structure = Structure::new(&pos, &headings, 0.028).unwrap();
        let settings = SimSettings {
            duration: 2.0,
            ..SimSettings::default()
        };
        let tr = Trajectory::parse("figure8").unwrap();
        let configuration = Configuration {
            name: name.into(),
            headings,
        };
        run_configuration(configuration, structure, &tr, &settings).unwrap()
    }

    fn ring_tangential() -> Vec<f64> {
        tangential(&ring())
    }

    #[test]
    fn an_isotropic_direction_panel_is_flat_on_a_sensible_range_and_says_so() {
        let t = ring_tangential();
        let shifted: Vec<f64> = t.iter().map(|h| h + std::f64::consts::PI).collect();
        let rows = [row("optimized", t), row("tangential", shifted)];
        let grid = comparison_grid("ring", &rows, 0.01);
        let sweep = &grid.panels[grid.panels.len() - 1];
        let level = 6.0 / (2.0 * 0.028 * 0.028);
        let (lo, hi) = sweep.y_range.expect("a fixed range for a flat panel");
        assert_eq!(lo, 0.0);
        assert!((hi / (1.25 * level) - 1.0).abs() < 1e-9, "{hi}");
        assert!(sweep.title.contains("isotropic"), "{}", sweep.title);
        // The second configuration is the first one modulo π: drawn once, and the title says so.
        assert_eq!(sweep.series.len(), 1);
        assert!(
            grid.title.contains("tangential = optimized"),
            "{}",
            grid.title
        );
        // One configuration left: its cumulative energy is in the legend, not in a panel.
        assert_eq!(grid.panels.len(), 1);
        let svg = grid.svg().unwrap();
        assert!(svg.contains("isotropic") && svg.contains("same headings"));
    }

    #[test]
    fn an_anisotropic_panel_keeps_its_data_range_and_distinct_rows_are_not_marked_equal() {
        let alt = vec![0.0, 1.5, 0.0, 1.5, 0.0, 0.3];
        let rows = [row("other", alt), row("optimized", ring_tangential())];
        let grid = comparison_grid("ring", &rows, 0.01);
        let sweep = &grid.panels[grid.panels.len() - 1];
        // From 0, not from the curve's minimum, with ticks at the four directions.
        assert_eq!(sweep.y_range.map(|r| r.0), Some(0.0));
        assert_eq!(
            sweep.x_ticks.as_deref(),
            Some(&[0.0, 90.0, 180.0, 270.0, 360.0][..])
        );
        assert!(!sweep.title.contains("isotropic"));
        // The optimized row is drawn first (the reference), whatever the row order.
        assert!(sweep.series[0].label.starts_with("optimized"));
        assert!(!sweep.series[1].label.contains("(="));
        assert!(!sweep.series[1].dashed);
    }

    #[test]
    fn coinciding_cumulative_curves_are_told_apart_from_distinct_ones() {
        let line = |slope: f64| {
            (0..50)
                .map(|k| (k as f64, slope * k as f64))
                .collect::<Vec<_>>()
        };
        assert!(curves_coincide(&[line(1.0), line(1.005)]));
        assert!(!curves_coincide(&[line(1.0), line(1.1)]));
        assert!(!curves_coincide(&[line(1.0)]));
    }

    #[test]
    fn isotropy_uses_the_documented_relative_tolerance() {
        let flat: Vec<(f64, f64)> = (0..10)
            .map(|k| (k as f64, 3826.5 + 1e-9 * k as f64))
            .collect();
        assert!(isotropic_level(&flat).is_some());
        let wavy: Vec<(f64, f64)> = (0..10)
            .map(|k| (k as f64, 3826.5 + 0.01 * k as f64))
            .collect();
        assert_eq!(isotropic_level(&wavy), None);
        assert_eq!(isotropic_level(&[]), None);
    }
}
