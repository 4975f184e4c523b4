//! Generated formation families: rings, lines, rectangular grids and hexagonal discs.
//!
//! All use the default module (R = 0.028 m, d = 0.100 m) and return validated formations.

use super::{Formation, FormationError, DEFAULT_MODULE_DIAMETER as D};
use crate::math;

/// n modules on a circle, neighbours docked: radius d / (2 sin(π/n)), metres.
pub fn ring(n: usize) -> Result<Formation, FormationError> {
    let r = D / (2.0 * math::sin(std::f64::consts::PI / n as f64));
    let centers: Vec<[f64; 2]> = (0..n)
        .map(|i| {
            let a = 2.0 * std::f64::consts::PI * i as f64 / n as f64;
            [r * math::cos(a), r * math::sin(a)]
        })
        .collect();
    Formation::from_centers(&format!("ring-{n}"), &centers)
}

/// n modules in a straight line along x, spacing d.
pub fn line(n: usize) -> Result<Formation, FormationError> {
    let centers: Vec<[f64; 2]> = (0..n).map(|i| [D * i as f64, 0.0]).collect();
    Formation::from_centers(&format!("line-{n}"), &centers)
}

/// A rows × cols square grid (90° docks), spacing d; the paper's Case 2 rectangle is `grid(2, 3)`.
pub fn grid(rows: usize, cols: usize) -> Result<Formation, FormationError> {
    let mut centers = Vec::with_capacity(rows * cols);
    for r in 0..rows {
        for c in 0..cols {
            centers.push([D * c as f64, D * r as f64]);
        }
    }
    Formation::from_centers(&format!("grid-{rows}x{cols}"), &centers)
}

/// All triangular-lattice sites within hex distance `radius` of a center module (60° docks).
///
/// `hexdisc(1)` is the 7-module flower; `hexdisc(k)` has 3k(k+1)+1 modules.
pub fn hexdisc(radius: usize) -> Result<Formation, FormationError> {
    let k = radius as i64;
    let mut centers = Vec::new();
    for q in -k..=k {
        for r in (-k).max(-q - k)..=k.min(-q + k) {
            centers.push(axial_to_xy(q, r));
        }
    }
    Formation::from_centers(&format!("hexdisc-{radius}"), &centers)
}

/// The n triangular-lattice sites nearest a center module (ties broken by angle): a compact disc.
pub fn compact_disc(n: usize) -> Result<Formation, FormationError> {
    let mut radius = 0;
    while 3 * radius * (radius + 1) + 1 < n {
        radius += 1;
    }
    let mut p = hexdisc(radius)?.positions();
    let key = |q: &[f64; 2]| {
        (
            (math::hypot(q[0], q[1]) * 1e9).round() as i64,
            math::atan2(q[1], q[0]),
        )
    };
    p.sort_by(|a, b| {
        let (ka, kb) = (key(a), key(b));
        ka.0.cmp(&kb.0).then(ka.1.total_cmp(&kb.1))
    });
    p.truncate(n);
    Formation::from_centers(&format!("disc-{n}"), &p)
}

/// Center of triangular-lattice site (q, r) in axial coordinates, metres: q·(d, 0) + r·(d/2, d√3/2).
pub fn axial_to_xy(q: i64, r: i64) -> [f64; 2] {
    let (q, r) = (q as f64, r as f64);
    [D * (q + 0.5 * r), D * r * 3f64.sqrt() / 2.0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn families_validate_and_have_the_right_size() {
        assert_eq!(ring(6).unwrap().len(), 6);
        assert_eq!(ring(12).unwrap().docks.len(), 12);
        assert_eq!(line(4).unwrap().docks.len(), 3);
        let g = grid(2, 3).unwrap();
        assert_eq!((g.len(), g.docks.len()), (6, 7));
        let h = hexdisc(1).unwrap();
        assert_eq!((h.len(), h.docks.len()), (7, 12));
        assert_eq!(hexdisc(3).unwrap().len(), 37);
        assert_eq!(compact_disc(50).unwrap().len(), 50);
    }
}
