//! The physical ranges every number of a formation file must lie in (docs/design.md#the-formation-file).
//!
//! The ranges are wide enough for any robot built from docking wheeled modules (and for a file
//! written in millimetres by mistake to still be read), and narrow enough that every quantity
//! derived from them — M, σ_max² ∝ n/R², cond(M), the simulated wheel speeds — stays a finite,
//! meaningful number. A value outside is rejected naming the file and the field.

use super::{field_err, FormationError, Module};
use crate::math;

/// Accepted omni-wheel radius R, metres (0.1 mm to 100 m; the paper's module has 0.028 m).
pub const WHEEL_RADIUS_RANGE: (f64, f64) = (1e-4, 1e2);

/// Accepted docked center distance d, metres (1 mm to 1 km; the paper's module has 0.1 m).
pub const MODULE_DIAMETER_RANGE: (f64, f64) = (1e-3, 1e3);

/// Module centers lie within this many module diameters of the file's (0, 0) in x and in y: room
/// for a line of 10⁶ modules, while the 1 % dock tolerance stays ten million ulps wide.
pub const MAX_COORDINATE_DIAMETERS: f64 = 1e6;

/// The structure origin lies within this many (structure radius + d) of the centroid of the module
/// centers. Moving the origin a distance L away shears M's third column by L, so cond(M) grows
/// like L²: at 100 radii it is already ~10⁴ times the centroid's, and past it neither an optimum
/// nor a simulation is meaningful.
pub const MAX_ORIGIN_DISTANCE_RADII: f64 = 100.0;

/// Checks `value` (metres) of `field` against `range`, or returns the default.
pub(super) fn length_in_range(
    file: &str,
    field: &str,
    value: Option<f64>,
    default: f64,
    range: (f64, f64),
) -> Result<f64, FormationError> {
    let Some(v) = value else {
        return Ok(default);
    };
    if v.is_finite() && v >= range.0 && v <= range.1 {
        Ok(v)
    } else {
        Err(field_err(
            file,
            field,
            format!(
                "must be a positive number of metres, between {:e} m and {:e} m, got {v:e}",
                range.0, range.1
            ),
        ))
    }
}

/// The wheel must fit inside its module: R ≤ d/2.
pub(super) fn check_wheel_fits(
    file: &str,
    radius: f64,
    diameter: f64,
) -> Result<(), FormationError> {
    if radius <= 0.5 * diameter {
        Ok(())
    } else {
        Err(field_err(
            file,
            "wheel_radius",
            format!(
                "{radius} m is more than half the module diameter {diameter} m: the wheel sits inside its module"
            ),
        ))
    }
}

/// Every module center within [`MAX_COORDINATE_DIAMETERS`]·d of (0, 0) in x and y.
pub(super) fn check_coordinates(
    file: &str,
    modules: &[Module],
    diameter: f64,
) -> Result<(), FormationError> {
    let limit = MAX_COORDINATE_DIAMETERS * diameter;
    for (i, m) in modules.iter().enumerate() {
        for (axis, v) in [("x", m.x), ("y", m.y)] {
            if v.abs() > limit {
                return Err(field_err(
                    file,
                    format!("modules[{i}].{axis}"),
                    format!("{v} m is farther than {limit:e} m ({MAX_COORDINATE_DIAMETERS:e} module diameters) from 0"),
                ));
            }
        }
    }
    Ok(())
}

/// The origin within [`MAX_ORIGIN_DISTANCE_RADII`]·(ρ + d) of the centroid, ρ the largest distance
/// of a module center from the centroid (metres).
pub(super) fn check_origin_distance(
    file: &str,
    origin: [f64; 2],
    centroid: [f64; 2],
    modules: &[Module],
    diameter: f64,
) -> Result<(), FormationError> {
    let rho = modules
        .iter()
        .map(|m| math::hypot(m.x - centroid[0], m.y - centroid[1]))
        .fold(0.0, f64::max);
    let limit = MAX_ORIGIN_DISTANCE_RADII * (rho + diameter);
    let dist = math::hypot(origin[0] - centroid[0], origin[1] - centroid[1]);
    if dist <= limit {
        Ok(())
    } else {
        Err(field_err(
            file,
            "origin",
            format!(
                "is {dist:.4e} m from the centroid of the module centers; at most \
                 {MAX_ORIGIN_DISTANCE_RADII} × (structure radius {rho:.4} m + module diameter \
                 {diameter} m) = {limit:.4} m is accepted (farther, cond(M) grows with the square \
                 of the distance)"
            ),
        ))
    }
}
