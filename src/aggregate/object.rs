//! The object to cage and carry: a cylinder (a disk in the plane) or a simple polygon, described in
//! its own frame with the origin at its reference point (placed at the structure's origin).
//!
//! Named on the command line as `cylinder:radius=R` or `polygon:x1,y1,x2,y2,x3,y3[,...]` (vertices in
//! metres, in order, around the origin).

use super::AggregateError;
use crate::kinematics::{structure_point_to_world, world_point_to_structure};
use crate::math;
use crate::spec::{numbers, split_name, Domain, ParamError, Params};

/// The object to cage.
#[derive(Debug, Clone, PartialEq)]
pub enum Object {
    /// A vertical cylinder (a disk of `radius` m about the origin).
    Cylinder {
        /// Radius, m (> 0).
        radius: f64,
    },
    /// A simple polygon (m, object frame) whose interior contains the origin.
    Polygon {
        /// Vertices in order (either orientation), m.
        vertices: Vec<[f64; 2]>,
    },
}

fn spec_err(spec: &str, message: impl Into<String>) -> AggregateError {
    AggregateError::Object {
        spec: spec.to_string(),
        message: message.into(),
    }
}

/// Whether segments ab and cd cross (proper intersection or touching, not sharing an endpoint index).
fn segments_intersect(a: [f64; 2], b: [f64; 2], c: [f64; 2], d: [f64; 2]) -> bool {
    let orient = |p: [f64; 2], q: [f64; 2], r: [f64; 2]| {
        (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])
    };
    let (d1, d2) = (orient(c, d, a), orient(c, d, b));
    let (d3, d4) = (orient(a, b, c), orient(a, b, d));
    ((d1 > 0.0) != (d2 > 0.0) && d1 != 0.0 && d2 != 0.0)
        && ((d3 > 0.0) != (d4 > 0.0) && d3 != 0.0 && d4 != 0.0)
}

/// Distance from `p` to segment ab, m.
pub(crate) fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (abx, aby) = (b[0] - a[0], b[1] - a[1]);
    let l2 = abx * abx + aby * aby;
    let t = if l2 > 0.0 {
        (((p[0] - a[0]) * abx + (p[1] - a[1]) * aby) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    math::hypot(p[0] - a[0] - t * abx, p[1] - a[1] - t * aby)
}

/// Whether `p` is inside the polygon (even-odd rule).
pub(crate) fn inside(p: [f64; 2], v: &[[f64; 2]]) -> bool {
    let mut c = false;
    for k in 0..v.len() {
        let (a, b) = (v[k], v[(k + 1) % v.len()]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x = a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1]);
            if p[0] < x {
                c = !c;
            }
        }
    }
    c
}

impl Object {
    /// Parses `cylinder:radius=R` or `polygon:x1,y1,x2,y2,...` (metres).
    pub fn parse(spec: &str) -> Result<Object, AggregateError> {
        let bad = |e: ParamError| spec_err(spec, e.to_string());
        match split_name(spec) {
            ("cylinder", body) => {
                let params = Params::parse(body, &["radius"]).map_err(bad)?;
                let radius = params
                    .number("radius", Domain::Positive)
                    .map_err(bad)?
                    .ok_or_else(|| bad(ParamError::missing("radius", "cylinder:radius=R (metres)")))?;
                Ok(Object::Cylinder { radius })
            }
            ("polygon", body) => {
                let nums = numbers(body.unwrap_or("")).map_err(bad)?;
                if nums.len() % 2 != 0 || nums.len() < 6 {
                    return Err(spec_err(
                        spec,
                        format!(
                            "expected at least 3 vertices as x1,y1,x2,y2,x3,y3 (metres), found {} numbers",
                            nums.len()
                        ),
                    ));
                }
                let vertices: Vec<[f64; 2]> = nums.chunks(2).map(|c| [c[0], c[1]]).collect();
                Object::polygon(vertices).map_err(|m| spec_err(spec, m))
            }
            (other, _) => Err(spec_err(
                spec,
                format!("unknown object \"{other}\" (known: cylinder:radius=R, polygon:x1,y1,x2,y2,...)"),
            )),
        }
    }

    /// A polygon object; errors unless it is simple, has area and contains the origin.
    pub fn polygon(vertices: Vec<[f64; 2]>) -> Result<Object, String> {
        let n = vertices.len();
        if n < 3 {
            return Err(format!("a polygon needs at least 3 vertices, found {n}"));
        }
        let area2: f64 = (0..n)
            .map(|k| {
                let (a, b) = (vertices[k], vertices[(k + 1) % n]);
                a[0] * b[1] - a[1] * b[0]
            })
            .sum();
        if area2.abs() < 1e-12 {
            return Err("the polygon has no area".into());
        }
        for i in 0..n {
            for j in i + 1..n {
                let adjacent = j == i + 1 || (i == 0 && j == n - 1);
                if adjacent {
                    continue;
                }
                if segments_intersect(
                    vertices[i],
                    vertices[(i + 1) % n],
                    vertices[j],
                    vertices[(j + 1) % n],
                ) {
                    return Err(format!(
                        "edges {i} and {j} cross: the polygon is not simple"
                    ));
                }
            }
        }
        if !inside([0.0, 0.0], &vertices) {
            return Err("the origin (the object's reference point, placed at the structure origin) must be inside the polygon".into());
        }
        Ok(Object::Polygon { vertices })
    }

    /// Radius of the largest disk about the origin inside the object, m: an object that contains
    /// this disk cannot pass through a gap narrower than twice it.
    pub fn inner_radius(&self) -> f64 {
        match self {
            Object::Cylinder { radius } => *radius,
            Object::Polygon { vertices } => {
                let n = vertices.len();
                (0..n)
                    .map(|k| segment_distance([0.0, 0.0], vertices[k], vertices[(k + 1) % n]))
                    .fold(f64::INFINITY, f64::min)
            }
        }
    }

    /// Radius of the smallest disk about the origin containing the object, m (it may turn freely inside it).
    pub fn outer_radius(&self) -> f64 {
        match self {
            Object::Cylinder { radius } => *radius,
            Object::Polygon { vertices } => vertices
                .iter()
                .map(|v| math::hypot(v[0], v[1]))
                .fold(0.0, f64::max),
        }
    }

    /// Signed distance, m, from world point `p` to the object's boundary with the object at `pose`
    /// (x m, y m, ψ rad): positive outside, negative inside.
    pub fn signed_distance(&self, p: [f64; 2], pose: [f64; 3]) -> f64 {
        let q = world_point_to_structure(pose, p);
        match self {
            Object::Cylinder { radius } => math::hypot(q[0], q[1]) - radius,
            Object::Polygon { vertices } => {
                let n = vertices.len();
                let d = (0..n)
                    .map(|k| segment_distance(q, vertices[k], vertices[(k + 1) % n]))
                    .fold(f64::INFINITY, f64::min);
                if inside(q, vertices) {
                    -d
                } else {
                    d
                }
            }
        }
    }

    /// The outline in the world with the object at `pose` (a 48-gon for a cylinder), m.
    pub fn outline(&self, pose: [f64; 3]) -> Vec<[f64; 2]> {
        let place = |q: [f64; 2]| structure_point_to_world(pose, q);
        match self {
            Object::Cylinder { radius } => (0..48)
                .map(|k| {
                    let a = k as f64 * std::f64::consts::TAU / 48.0;
                    place([radius * math::cos(a), radius * math::sin(a)])
                })
                .collect(),
            Object::Polygon { vertices } => vertices.iter().map(|&v| place(v)).collect(),
        }
    }

    /// The spec this object parses from (shortest round-trip numbers).
    pub fn spec(&self) -> String {
        match self {
            Object::Cylinder { radius } => format!("cylinder:radius={radius}"),
            Object::Polygon { vertices } => {
                let v: Vec<String> = vertices
                    .iter()
                    .map(|p| format!("{},{}", p[0], p[1]))
                    .collect();
                format!("polygon:{}", v.join(","))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_round_trips_and_rejects_bad_specs() {
        let c = Object::parse("cylinder:radius=0.04").unwrap();
        assert_eq!(c, Object::Cylinder { radius: 0.04 });
        assert_eq!(Object::parse(&c.spec()).unwrap(), c);
        let p = Object::parse("polygon:0.03,0.03,-0.03,0.03,-0.03,-0.03,0.03,-0.03").unwrap();
        assert!((p.inner_radius() - 0.03).abs() < 1e-15);
        assert!((p.outer_radius() - 0.03 * 2f64.sqrt()).abs() < 1e-15);
        assert_eq!(Object::parse(&p.spec()).unwrap(), p);
        for bad in [
            "cylinder",
            "cylinder:radius=-1",
            "cylinder:radius=abc",
            "cylinder:r=0.1",
            "sphere:radius=1",
            "polygon:0,0,1",
            "polygon:1,1,2,1,2,2",         // origin outside
            "polygon:1,1,-1,-1,1,-1,-1,1", // bow tie
            "polygon:0,0,1,1,2,2",         // no area
        ] {
            let e = Object::parse(bad).unwrap_err();
            assert!(e.to_string().contains(bad), "{bad}: {e}");
        }
    }

    #[test]
    fn signed_distance_is_negative_inside() {
        let sq = Object::parse("polygon:0.03,0.03,-0.03,0.03,-0.03,-0.03,0.03,-0.03").unwrap();
        assert!((sq.signed_distance([0.0, 0.0], [0.0; 3]) + 0.03).abs() < 1e-15);
        assert!((sq.signed_distance([0.1, 0.0], [0.0; 3]) - 0.07).abs() < 1e-15);
        // Turned by 45°, the corner points along +x.
        let d = sq.signed_distance([0.1, 0.0], [0.0, 0.0, std::f64::consts::FRAC_PI_4]);
        assert!((d - (0.1 - 0.03 * 2f64.sqrt())).abs() < 1e-12, "{d}");
        let cyl = Object::Cylinder { radius: 0.05 };
        assert!((cyl.signed_distance([1.0, 0.0], [1.0, 0.2, 0.0]) - 0.15).abs() < 1e-15);
    }
}
