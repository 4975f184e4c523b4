//! The caging check (paper Case 4): the object, placed at the structure's origin, fits among the
//! modules without overlap and cannot escape.
//!
//! Modules are disks of radius d/2 (the 24-gon's inradius; its corners stick out by 0.86 %, which
//! docked neighbours never touch). The object is summarised by two radii about its reference point:
//! it fits when the disk of its outer radius (it may turn freely) misses every module, and it
//! cannot escape when a ring of modules surrounds it whose every gap is narrower than twice its
//! inner radius (the disk inside it cannot pass a narrower gap, so neither can the object). Exact
//! for cylinders, conservative for polygons.
//!
//! The ring search: the gap between modules i and j is 0 when they are docked and
//! |r_i − r_j| − d otherwise. Adding pairs in order of increasing gap to a union-find that tracks
//! the angle each module subtends about the origin, the first pair that closes a cycle winding
//! around the origin gives the smallest possible widest gap of any surrounding ring (the
//! bottleneck); the object is caged when that gap is narrower than the object.

use crate::math;
use serde::Serialize;

use super::Object;
use crate::formation::Formation;
use crate::trajectory::wrap_angle;

/// Slack on the fit test, m (rounding in file coordinates).
pub const FIT_TOLERANCE: f64 = 1e-9;

/// Result of the caging check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CageReport {
    /// Whether the object fits and cannot escape.
    pub caged: bool,
    /// Whether the object fits without overlapping any module.
    pub fits: bool,
    /// Smallest distance between the object (its outer disk) and a module contour, m; negative
    /// when they overlap.
    pub clearance: f64,
    /// Radius of the largest cylinder about the structure origin that fits, m.
    pub inner_clearance_radius: f64,
    /// The object's inner radius (half the narrowest gap it cannot pass), m.
    pub object_inner_radius: f64,
    /// The object's outer radius (it turns freely within it), m.
    pub object_outer_radius: f64,
    /// Widest gap of the tightest ring of modules around the origin, m (None: no ring surrounds it).
    pub escape_gap: Option<f64>,
    /// Why the object is not caged (None when it is).
    pub reason: Option<String>,
}

/// Weighted union-find: each node's angle about the origin relative to its root, rad.
struct Winding {
    parent: Vec<usize>,
    offset: Vec<f64>,
}

impl Winding {
    fn new(n: usize) -> Winding {
        Winding {
            parent: (0..n).collect(),
            offset: vec![0.0; n],
        }
    }

    /// Root of `x` and the angle swept from the root to `x` along the tree, rad.
    fn find(&mut self, x: usize) -> (usize, f64) {
        let p = self.parent[x];
        if p == x {
            return (x, 0.0);
        }
        let (root, to_parent) = self.find(p);
        self.parent[x] = root;
        self.offset[x] += to_parent;
        (root, self.offset[x])
    }

    /// Adds an edge u → v sweeping `angle` (rad); returns true if it closes a cycle that winds
    /// around the origin.
    fn add(&mut self, u: usize, v: usize, angle: f64) -> bool {
        let (ru, pu) = self.find(u);
        let (rv, pv) = self.find(v);
        if ru == rv {
            return (pu + angle - pv).abs() > std::f64::consts::PI;
        }
        self.parent[rv] = ru;
        self.offset[rv] = pu + angle - pv;
        false
    }
}

/// Checks whether `object`, placed at the formation's structure origin, is caged.
pub fn check_cage(formation: &Formation, object: &Object) -> CageReport {
    let positions = formation.positions();
    let ids: Vec<&str> = formation.modules.iter().map(|m| m.id.as_str()).collect();
    cage_of(
        &positions,
        &formation.docks,
        &ids,
        formation.module_diameter,
        object,
    )
}

/// The caging check on module centres `positions` (m, structure frame, object at the origin).
pub fn cage_of(
    positions: &[[f64; 2]],
    docks: &[(usize, usize)],
    ids: &[&str],
    diameter: f64,
    object: &Object,
) -> CageReport {
    let n = positions.len();
    let (inner, outer) = (object.inner_radius(), object.outer_radius());
    let (nearest, dist) = positions
        .iter()
        .enumerate()
        .map(|(i, r)| (i, math::hypot(r[0], r[1])))
        .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
    let inner_clearance_radius = dist - 0.5 * diameter;
    let clearance = inner_clearance_radius - outer;
    let fits = clearance >= -FIT_TOLERANCE;

    let docked = |i: usize, j: usize| {
        docks
            .iter()
            .any(|&(a, b)| (a, b) == (i, j) || (b, a) == (i, j))
    };
    let mut edges: Vec<(f64, usize, usize)> = Vec::with_capacity(n * n.saturating_sub(1) / 2);
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (positions[i], positions[j]);
            let gap = if docked(i, j) {
                0.0
            } else {
                (math::hypot(a[0] - b[0], a[1] - b[1]) - diameter).max(0.0)
            };
            edges.push((gap, i, j));
        }
    }
    edges.sort_by(|x, y| x.0.total_cmp(&y.0).then((x.1, x.2).cmp(&(y.1, y.2))));
    let mut w = Winding::new(n);
    let mut escape_gap = None;
    for &(gap, i, j) in &edges {
        let (a, b) = (positions[i], positions[j]);
        let angle = wrap_angle(math::atan2(b[1], b[0]) - math::atan2(a[1], a[0]));
        if w.add(i, j, angle) {
            escape_gap = Some(gap);
            break;
        }
    }
    let reason = if inner_clearance_radius < 0.0 {
        Some(format!(
            "the object does not fit: the structure origin lies inside module {}, so no object fits there",
            ids.get(nearest).copied().unwrap_or("?")
        ))
    } else if !fits {
        Some(format!(
            "the object does not fit: it reaches {:.4} m into module {} (the largest cylinder about the \
             structure origin that fits has radius {:.4} m; the object needs {:.4} m)",
            -clearance,
            ids.get(nearest).copied().unwrap_or("?"),
            inner_clearance_radius,
            outer
        ))
    } else {
        match escape_gap {
            None => Some(
                "the object can escape: no ring of modules surrounds the structure origin".to_string(),
            ),
            Some(g) if g >= 2.0 * inner => Some(format!(
                "the object can escape: the tightest ring of modules around it has a gap of {g:.4} m, \
                 not narrower than the object's width {:.4} m",
                2.0 * inner
            )),
            Some(_) => None,
        }
    };
    CageReport {
        caged: reason.is_none(),
        fits,
        clearance,
        inner_clearance_radius,
        object_inner_radius: inner,
        object_outer_radius: outer,
        escape_gap,
        reason,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ring(n: usize, radius: f64) -> Vec<[f64; 2]> {
        (0..n)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / n as f64;
                [radius * a.cos(), radius * a.sin()]
            })
            .collect()
    }

    fn ids(n: usize) -> Vec<String> {
        (0..n).map(|i| format!("m{i}")).collect()
    }

    fn check(p: &[[f64; 2]], docks: &[(usize, usize)], object: &Object) -> CageReport {
        let ids = ids(p.len());
        let ids: Vec<&str> = ids.iter().map(String::as_str).collect();
        cage_of(p, docks, &ids, 0.1, object)
    }

    #[test]
    fn an_open_ring_lets_a_small_object_out_and_holds_a_large_one() {
        // Twelve modules on a circle of radius 0.3 m: gaps of 2·0.3·sin(15°) − 0.1 ≈ 0.0553 m.
        let p = ring(12, 0.3);
        let gap = 2.0 * 0.3 * (std::f64::consts::PI / 12.0).sin() - 0.1;
        let small = check(&p, &[], &Object::Cylinder { radius: 0.02 });
        assert!(!small.caged && small.fits, "{small:?}");
        assert!((small.escape_gap.unwrap() - gap).abs() < 1e-12);
        assert!(small.reason.unwrap().contains("escape"));
        let large = check(&p, &[], &Object::Cylinder { radius: 0.03 });
        assert!(large.caged, "{large:?}");
        assert!((large.inner_clearance_radius - 0.25).abs() < 1e-12);
    }

    #[test]
    fn a_line_surrounds_nothing() {
        let p: Vec<[f64; 2]> = (0..5).map(|i| [0.1 * i as f64 - 0.2, 0.2]).collect();
        let r = check(
            &p,
            &[(0, 1), (1, 2), (2, 3), (3, 4)],
            &Object::Cylinder { radius: 0.05 },
        );
        assert!(r.fits && !r.caged && r.escape_gap.is_none(), "{r:?}");
    }

    #[test]
    fn a_ring_not_around_the_origin_does_not_cage() {
        // A hexagonal ring whose hole is at (1, 0), far from the origin where the object is.
        let p: Vec<[f64; 2]> = ring(6, 0.1).iter().map(|q| [q[0] + 1.0, q[1]]).collect();
        let r = check(&p, &[], &Object::Cylinder { radius: 0.01 });
        assert!(r.fits && r.escape_gap.is_none() && !r.caged, "{r:?}");
    }
}
