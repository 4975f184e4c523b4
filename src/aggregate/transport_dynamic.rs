//! The transport stage under the dynamic model: the docked structure runs on the rapier2d plant
//! ([`crate::sim::plant::dynamic::DynamicPlant`]) and the caged object is a free rigid body on the
//! ground (a cylinder, or the convex hull of the polygon) of mass `payload_mass`, with Coulomb
//! ground friction `object_friction`. The modules touch it only through contacts, so whether it
//! stays caged is decided by the physics, not assumed; nothing is carried on the structure.
//!
//! **Escape.** At every control step the object's centre is taken in the structure frame. It
//! counts as escaped when it is farther from the structure origin than the cage's inner
//! clearance radius (the largest disk about the origin that misses every module: a rigid object
//! whose centre goes past the modules' inner edge is squeezing between them or is out), or when
//! it lies outside the polygon of the module centres (taken in angular order about the origin).
//!
//! The step records also give the dock failures, the electrical energy, the copper loss and the
//! slip fraction of the run.

use super::{AggregateError, AggregateSettings, Object, TransportPhysics};
use crate::math;
use crate::physics::{ObjectShape, ObjectSpec};
use crate::sim::engine::Plant;
use crate::sim::plant::{DynamicPlant, WheelStep};
use crate::sim::{simulate_on, DynamicModel, SimReport, SimSettings, SimTrace, Structure};

/// A dynamic plant that also records the object's pose at the start of every control step.
struct Recording<'a> {
    inner: DynamicPlant<'a>,
    /// Object pose (x m, y m, angle rad, world) before each step, then after the last.
    object: Vec<[f64; 3]>,
}

impl Recording<'_> {
    fn object_pose(&self) -> [f64; 3] {
        self.inner.physics().object_pose().unwrap_or([0.0; 3])
    }
}

impl Plant for Recording<'_> {
    type Step = WheelStep;

    fn pose(&self) -> [f64; 3] {
        self.inner.pose()
    }

    fn blank_step(&self) -> WheelStep {
        self.inner.blank_step()
    }

    fn step(&mut self, applied: Option<&[f64]>, dt: f64, out: &mut WheelStep) {
        let o = self.object_pose();
        self.object.push(o);
        self.inner.step(applied, dt, out);
    }
}

/// The physics body of `object` at `pose` (x m, y m, ψ rad) with `mass` kg and ground friction
/// `friction`.
pub fn object_body(object: &Object, pose: [f64; 3], mass: f64, friction: f64) -> ObjectSpec {
    let shape = match object {
        Object::Cylinder { radius } => ObjectShape::Cylinder { radius: *radius },
        Object::Polygon { vertices } => ObjectShape::Polygon {
            vertices: vertices.clone(),
        },
    };
    ObjectSpec {
        shape,
        mass,
        ground_friction: friction,
        pose,
    }
}

/// The object's centre in the structure frame (m) with the structure at `pose` and the object at
/// `object` (world).
pub fn relative_centre(pose: [f64; 3], object: [f64; 3]) -> [f64; 2] {
    crate::kinematics::world_point_to_structure(pose, [object[0], object[1]])
}

/// The module centres (m) in angular order about the structure origin: the cage polygon.
fn centre_ring(centres: &[[f64; 2]]) -> Vec<[f64; 2]> {
    let mut ring: Vec<[f64; 2]> = centres.to_vec();
    ring.sort_by(|a, b| math::atan2(a[1], a[0]).total_cmp(&math::atan2(b[1], b[0])));
    ring
}

/// Whether `p` lies inside `ring`, the cage polygon of [`centre_ring`] (m).
fn inside_ring(p: [f64; 2], ring: &[[f64; 2]]) -> bool {
    ring.len() >= 3 && super::object::inside(p, ring)
}

/// Whether `p` lies inside the polygon of `centres` taken in angular order about the origin (m).
pub fn inside_centres(p: [f64; 2], centres: &[[f64; 2]]) -> bool {
    inside_ring(p, &centre_ring(centres))
}

/// What the dynamic transport run produced.
pub struct DynamicRun {
    /// The structure run's report (tracking, Σω², extras).
    pub report: SimReport,
    /// Its trace (one entry per control step).
    pub trace: SimTrace,
    /// The object's pose at every trace step (x m, y m, angle rad, world).
    pub object: Vec<[f64; 3]>,
    /// The dynamic figures of the report.
    pub physics: TransportPhysics,
}

/// Runs `structure` (module centres `centres`, structure frame, m) on the dynamic plant of
/// `model` along `trajectory` with `object` caged at the start pose; `escape_distance` (m) is the
/// offset beyond which the object counts as escaped.
pub fn run_dynamic(
    structure: &Structure,
    trajectory: &crate::trajectory::Trajectory,
    config: &SimSettings,
    model: &DynamicModel,
    (object, settings): (&Object, &AggregateSettings),
    escape_distance: f64,
) -> Result<DynamicRun, AggregateError> {
    let start = config.start_pose(trajectory);
    let body = object_body(
        object,
        start,
        settings.payload_mass,
        settings.object_friction,
    );
    let plant = DynamicPlant::new(structure, &model.physics, start, 0.0, Some(body))
        .map_err(|e| AggregateError::Sim(e.into()))?;
    let mut rec = Recording {
        inner: plant,
        object: Vec::new(),
    };
    let (report, trace) = simulate_on(structure, trajectory, config, &mut rec)?;
    if let Some(e) = rec.inner.take_error() {
        return Err(AggregateError::Sim(e.into()));
    }
    let trace = trace.ok_or_else(|| AggregateError::Internal("no transport trace".into()))?;
    let ring = centre_ring(structure.positions());
    let (mut escaped, mut max_offset) = (false, 0.0f64);
    for (p, o) in trace.pose.iter().zip(&rec.object) {
        let q = relative_centre(*p, *o);
        let offset = math::hypot(q[0], q[1]);
        max_offset = max_offset.max(offset);
        escaped |= offset > escape_distance || !inside_ring(q, &ring);
    }
    let x = report.extras.clone().unwrap_or_default();
    let physics = TransportPhysics {
        model: "dynamic",
        object_escaped: escaped,
        object_max_offset: max_offset,
        escape_distance,
        contact_penetration: 0.0,
        object_friction: settings.object_friction,
        dock_failures: x.dock_failures,
        electrical_energy: x.electrical_energy,
        copper_loss: x.copper_loss_energy,
        slip_fraction: x.slip_fraction(),
    };
    Ok(DynamicRun {
        report,
        trace,
        object: rec.object,
        physics,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_centre_polygon_and_the_relative_centre() {
        let hex: Vec<[f64; 2]> = (0..6)
            .map(|k| {
                let a = k as f64 * std::f64::consts::FRAC_PI_3;
                [0.1 * a.cos(), 0.1 * a.sin()]
            })
            .collect();
        assert!(inside_centres([0.0, 0.0], &hex));
        assert!(inside_centres([0.08, 0.0], &hex));
        assert!(!inside_centres([0.0, 0.095], &hex));
        assert!(!inside_centres([0.2, 0.0], &hex));
        let q = relative_centre([1.0, 2.0, std::f64::consts::FRAC_PI_2], [1.0, 2.5, 0.0]);
        assert!((q[0] - 0.5).abs() < 1e-12 && q[1].abs() < 1e-12, "{q:?}");
    }
}
