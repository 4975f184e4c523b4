//! The payload as a real body: a cylinder or convex polygon with mass and Coulomb ground friction.
//!
//! The object touches the modules only through rapier's contacts, so whether it is caged,
//! pushed or left behind is decided by the physics. Its ground friction is applied as a force
//! each step, regularized and integrated implicitly so it is stable however small the
//! regularization speed v₀ is. With N = m g and the object's centre-of-mass velocity v:
//!
//! ```text
//! c = μ N / √(|v|² + v₀²),    F = −c v / (1 + c h / m)
//! ```
//!
//! which is the backward-Euler force of the linear law F = −c v (c frozen at the step start);
//! it never reverses the velocity and tends to μN·v/|v| when |v| ≫ v₀. Spinning is resisted
//! likewise by a torque of lever ρ = (2/3)·a (uniform pressure over a disk of radius a; for a
//! polygon a = √(area/π)):
//!
//! ```text
//! c_ω = μ N ρ² / √((ρ ω)² + v₀²),    τ = −c_ω ω / (1 + c_ω h / I)
//! ```
//!
//! Translation and spin are resisted independently (the coupling of a sliding, spinning
//! patch is neglected).

use crate::math;
use serde::{Deserialize, Serialize};

use super::PhysicsError;

/// The object's outline in its own frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", deny_unknown_fields)]
pub enum ObjectShape {
    /// A cylinder (disk seen from above) of this radius, m, centred on the object's origin.
    Cylinder {
        /// Radius, m.
        radius: f64,
    },
    /// A convex polygon (the convex hull of these vertices, object frame, m).
    Polygon {
        /// Vertices (x, y) in m.
        vertices: Vec<[f64; 2]>,
    },
}

/// A free object on the ground.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObjectSpec {
    /// Outline.
    pub shape: ObjectShape,
    /// Mass, kg.
    pub mass: f64,
    /// Coulomb friction coefficient with the ground, 1.
    pub ground_friction: f64,
    /// Initial pose (x m, y m, angle rad) of the object's origin, world frame.
    pub pose: [f64; 3],
}

/// Area of the polygon (shoelace), m²; positive when counter-clockwise.
fn signed_area(v: &[[f64; 2]]) -> f64 {
    let n = v.len();
    (0..n)
        .map(|i| {
            let (a, b) = (v[i], v[(i + 1) % n]);
            a[0] * b[1] - b[0] * a[1]
        })
        .sum::<f64>()
        * 0.5
}

impl ObjectSpec {
    /// Checks the numbers; errors name the field.
    pub fn validate(&self) -> Result<(), PhysicsError> {
        let bad = |field: &str, message: String| PhysicsError::Object {
            field: field.to_string(),
            message,
        };
        if !(self.mass.is_finite() && self.mass > 0.0) {
            return Err(bad(
                "mass",
                format!("{} must be a finite number > 0", self.mass),
            ));
        }
        if !(self.ground_friction.is_finite() && self.ground_friction >= 0.0) {
            return Err(bad(
                "ground_friction",
                format!("{} must be a finite number ≥ 0", self.ground_friction),
            ));
        }
        if self.pose.iter().any(|v| !v.is_finite()) {
            return Err(bad("pose", format!("{:?} must be finite", self.pose)));
        }
        match &self.shape {
            ObjectShape::Cylinder { radius } => {
                if !(radius.is_finite() && *radius > 0.0) {
                    return Err(bad(
                        "shape.radius",
                        format!("{radius} must be a finite number > 0"),
                    ));
                }
            }
            ObjectShape::Polygon { vertices } => {
                if vertices.len() < 3 || vertices.iter().flatten().any(|v| !v.is_finite()) {
                    return Err(bad(
                        "shape.vertices",
                        "need at least 3 finite vertices".to_string(),
                    ));
                }
                if signed_area(vertices).abs() < 1e-12 {
                    return Err(bad("shape.vertices", "the polygon has no area".to_string()));
                }
            }
        }
        Ok(())
    }

    /// The radius a of the equivalent disk for spin friction, m.
    pub fn equivalent_radius(&self) -> f64 {
        match &self.shape {
            ObjectShape::Cylinder { radius } => *radius,
            ObjectShape::Polygon { vertices } => {
                (signed_area(vertices).abs() / std::f64::consts::PI).sqrt()
            }
        }
    }
}

/// The object's ground-friction force (N, world) and torque (N·m) for a step of `h` s.
///
/// `velocity` is the centre-of-mass velocity (m/s), `spin` the angular velocity (rad/s),
/// `inertia` the moment of inertia about the centre of mass (kg·m²), `speed_scale` v₀ (m/s).
pub fn ground_friction(
    spec: &ObjectSpec,
    gravity: f64,
    velocity: [f64; 2],
    spin: f64,
    inertia: f64,
    speed_scale: f64,
    h: f64,
) -> ([f64; 2], f64) {
    let normal = spec.mass * gravity;
    let mu_n = spec.ground_friction * normal;
    let c = mu_n / math::hypot(math::hypot(velocity[0], velocity[1]), speed_scale);
    let k = c / (1.0 + c * h / spec.mass);
    let rho = 2.0 / 3.0 * spec.equivalent_radius();
    let c_spin = mu_n * rho * rho / math::hypot(rho * spin, speed_scale);
    let torque = -c_spin * spin / (1.0 + c_spin * h / inertia);
    ([-k * velocity[0], -k * velocity[1]], torque)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cylinder() -> ObjectSpec {
        ObjectSpec {
            shape: ObjectShape::Cylinder { radius: 0.04 },
            mass: 0.3,
            ground_friction: 0.4,
            pose: [0.0; 3],
        }
    }

    #[test]
    fn friction_saturates_at_mu_n_and_never_reverses_the_motion() {
        let s = cylinder();
        let (f, _) = ground_friction(&s, 9.81, [0.5, 0.0], 0.0, 1e-4, 0.001, 0.002);
        let mu_n = 0.4 * 0.3 * 9.81;
        assert!(
            f[0] < 0.0 && (f[0].abs() - mu_n).abs() < 0.02 * mu_n,
            "{f:?}"
        );
        // A slow object: one step of the force stops it at most, never reverses it.
        let v = 1e-4;
        let (f, t) = ground_friction(&s, 9.81, [v, 0.0], 0.2, 1e-4, 0.001, 0.002);
        let v_next = v + f[0] * 0.002 / s.mass;
        assert!((0.0..v).contains(&v_next), "{v_next}");
        let spin_next = 0.2 + t * 0.002 / 1e-4;
        assert!((0.0..0.2).contains(&spin_next), "{spin_next}");
    }

    #[test]
    fn validation_names_the_field() {
        let mut s = cylinder();
        s.mass = 0.0;
        assert!(
            matches!(s.validate(), Err(PhysicsError::Object { ref field, .. }) if field == "mass")
        );
        let p = ObjectSpec {
            shape: ObjectShape::Polygon {
                vertices: vec![[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]],
            },
            ..cylinder()
        };
        assert!(
            matches!(p.validate(), Err(PhysicsError::Object { ref field, .. }) if field == "shape.vertices")
        );
        let sq = ObjectSpec {
            shape: ObjectShape::Polygon {
                vertices: vec![[-0.05, -0.05], [0.05, -0.05], [0.05, 0.05], [-0.05, 0.05]],
            },
            ..cylinder()
        };
        sq.validate().unwrap();
        assert!((sq.equivalent_radius() - (0.01f64 / std::f64::consts::PI).sqrt()).abs() < 1e-12);
    }
}
