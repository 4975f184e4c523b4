//! The plant: one docked structure (and an optional object) in a rapier2d world, built and queried.
//!
//! The structure is one rigid body whose frame is the structure frame of M: its origin is the
//! origin of the module positions and its angle is ψ. Each module is a disk collider of the
//! module diameter at r_i with mass m_module. The carried payload P is the modules' footprint
//! shifted by `payload_offset`: n point masses P/n at r_i + offset, each with a disk's own
//! inertia, added to the body as one mass with its centre and inertia, so the centre of mass
//! follows an off-centre payload. rapier composes the mass and inertia. The wheel loads come
//! from the centre of mass by the spring model of [`super::loads`]. The world is top-down
//! (gravity zero in the plane); ground forces are ours (see `step.rs`).

use crate::math;
use rapier2d_f64::math::{Pose, Vector};
use rapier2d_f64::prelude::{
    ColliderBuilder, ColliderHandle, IntegrationParameters, MassProperties, PhysicsWorld,
    RigidBodyBuilder, RigidBodyHandle,
};

use super::docks::{infer_docks, DockGraph, DockLoad};
use super::ledger::PhysicsTotals;
use super::loads::WheelLoads;
use super::motor::{MotorModel, SpeedLoop};
use super::object::{ObjectShape, ObjectSpec};
use super::traction::{Grip, WheelContact};
use super::{PhysicsError, PhysicsSettings};
use crate::formation::{Formation, DOCK_TOLERANCE};

/// The object's body in the world.
pub(super) struct ObjectBody {
    /// What the caller asked for.
    pub spec: ObjectSpec,
    /// Its rigid body.
    pub body: RigidBodyHandle,
    /// Its collider.
    pub collider: ColliderHandle,
    /// Moment of inertia about its centre of mass, kg·m².
    pub inertia: f64,
}

/// A docked structure driven by DC-motor wheels on the ground, simulated with rapier2d.
pub struct DynamicStructure {
    pub(super) world: PhysicsWorld,
    pub(super) body: RigidBodyHandle,
    pub(super) module_colliders: Vec<ColliderHandle>,
    pub(super) object: Option<ObjectBody>,
    /// Module centres r_i, structure frame, m.
    pub(super) positions: Vec<[f64; 2]>,
    /// Drive directions e_i = (cos θ_i, sin θ_i), structure frame.
    pub(super) drive: Vec<[f64; 2]>,
    pub(super) radius: f64,
    pub(super) settings: PhysicsSettings,
    pub(super) motor: MotorModel,
    /// Normal force per wheel N_i in the current step, N.
    pub(super) normal: Vec<f64>,
    /// The wheel-load model (weight, centre of mass, spring distribution).
    pub(super) loads: WheelLoads,
    /// Centre-of-mass acceleration of the last step, structure frame, m/s².
    pub(super) accel: [f64; 2],
    /// One module's own mass, kg.
    pub(super) module_mass: f64,
    /// The payload mass each module carries, kg, at its centre plus `payload_offset`.
    pub(super) payload_share: f64,
    /// Structure mass (kg) and inertia about its centre of mass (kg·m²).
    pub(super) mass: f64,
    pub(super) inertia: f64,
    pub(super) loops: Vec<SpeedLoop>,
    pub(super) omega: Vec<f64>,
    pub(super) voltage: Vec<f64>,
    pub(super) current: Vec<f64>,
    pub(super) grip: Vec<Grip>,
    pub(super) docks: DockGraph,
    pub(super) dock_failed: Vec<bool>,
    pub(super) dock_peak: Vec<DockLoad>,
    pub(super) dock_load: Vec<DockLoad>,
    /// Unwrapped heading ψ, rad.
    pub(super) psi: f64,
    /// Physics step h = 1 / motor_rate, s.
    pub(super) h: f64,
    pub(super) totals: PhysicsTotals,
    pub(super) wheels: Vec<WheelContact>,
    pub(super) wrenches: Vec<[f64; 3]>,
}

/// Sizes, finiteness and overlaps of the modules (`diameter` in m).
fn check_modules(
    positions: &[[f64; 2]],
    headings: &[f64],
    diameter: f64,
) -> Result<(), PhysicsError> {
    let bad = |message: String| PhysicsError::Structure { message };
    if positions.is_empty() {
        return Err(bad("no modules".into()));
    }
    if positions.len() != headings.len() {
        return Err(bad(format!(
            "{} positions but {} headings",
            positions.len(),
            headings.len()
        )));
    }
    if positions
        .iter()
        .flatten()
        .chain(headings)
        .any(|v| !v.is_finite())
    {
        return Err(bad("positions and headings must be finite".into()));
    }
    for a in 0..positions.len() {
        for b in a + 1..positions.len() {
            let dist = math::hypot(
                positions[b][0] - positions[a][0],
                positions[b][1] - positions[a][1],
            );
            if dist < diameter * (1.0 - DOCK_TOLERANCE) {
                return Err(bad(format!(
                    "modules {a} and {b} overlap: centres {dist:.4} m apart, closer than the diameter {diameter} m"
                )));
            }
        }
    }
    Ok(())
}

/// The wheel radius (m), the initial pose and the carried payload (kg, at most `max`).
fn check_scalars(
    wheel_radius: f64,
    pose: [f64; 3],
    payload: f64,
    max: f64,
) -> Result<(), PhysicsError> {
    let bad = |message: String| PhysicsError::Structure { message };
    if pose.iter().any(|v| !v.is_finite()) {
        return Err(bad(format!("initial pose {pose:?} must be finite")));
    }
    if !(wheel_radius.is_finite() && wheel_radius > 0.0) {
        return Err(bad(format!("wheel radius {wheel_radius} must be > 0")));
    }
    if !(payload.is_finite() && (0.0..=max).contains(&payload)) {
        return Err(PhysicsError::Payload { mass: payload, max });
    }
    Ok(())
}

/// The docks' translational (N/m) and bending (N·m/rad) stiffness.
fn dock_stiffness(s: &PhysicsSettings) -> [f64; 2] {
    [s.dock_axial_stiffness, s.dock_bending_stiffness]
}

/// The carried payload's centre: the centroid of the module centres plus `offset` (m).
fn payload_centre(positions: &[[f64; 2]], offset: [f64; 2]) -> [f64; 2] {
    let k = positions.len() as f64;
    let (sx, sy) = positions
        .iter()
        .fold((0.0, 0.0), |(x, y), p| (x + p[0], y + p[1]));
    [sx / k + offset[0], sy / k + offset[1]]
}

/// Inertia about its own centre (kg·m²) of masses `share` kg at every module centre, each a disk
/// of radius `rho` m: the payload's footprint (a shift does not change it).
fn footprint_inertia(positions: &[[f64; 2]], share: f64, rho: f64) -> f64 {
    let c = payload_centre(positions, [0.0; 2]);
    positions
        .iter()
        .map(|p| share * ((p[0] - c[0]).powi(2) + (p[1] - c[1]).powi(2) + 0.5 * rho * rho))
        .sum()
}

/// Distance from point `p` to the object's outline (0 inside), m; `pose` the object's pose.
fn distance_to_object(spec: &ObjectSpec, p: [f64; 2]) -> f64 {
    let (s, c) = math::sin_cos(spec.pose[2]);
    let dx = p[0] - spec.pose[0];
    let dy = p[1] - spec.pose[1];
    let q = [c * dx + s * dy, -s * dx + c * dy];
    match &spec.shape {
        ObjectShape::Cylinder { radius } => (math::hypot(q[0], q[1]) - radius).max(0.0),
        ObjectShape::Polygon { vertices } => {
            let hull = ColliderBuilder::convex_hull(
                &vertices
                    .iter()
                    .map(|v| Vector::new(v[0], v[1]))
                    .collect::<Vec<_>>(),
            );
            let Some(hull) = hull else { return 0.0 };
            let collider = hull.build();
            let point = rapier2d_f64::parry::query::PointQuery::distance_to_local_point(
                collider.shape(),
                Vector::new(q[0], q[1]),
                true,
            );
            point.max(0.0)
        }
    }
}

fn build_world(h: f64) -> PhysicsWorld {
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::ZERO;
    world.integration_parameters = IntegrationParameters {
        dt: h,
        // Our bodies are decimetres across: rapier's tolerances scale with this.
        length_unit: 0.1,
        contact_clustering: false,
        ..IntegrationParameters::default()
    };
    world
}

impl DynamicStructure {
    /// A structure of modules at `positions` (structure frame, m) with wheel `headings` (rad).
    ///
    /// `initial_pose` = (x m, y m, ψ rad) of the structure-frame origin in the world;
    /// `carried_payload` (kg) rides on the structure, at most `max_payload_per_module` per
    /// module; `object` is an optional free body on the ground. Docks are inferred from the
    /// centre distances (one diameter apart); [`DynamicStructure::with_docks`] replaces them.
    pub fn new(
        positions: &[[f64; 2]],
        headings: &[f64],
        wheel_radius: f64,
        settings: &PhysicsSettings,
        initial_pose: [f64; 3],
        carried_payload: f64,
        object: Option<ObjectSpec>,
    ) -> Result<DynamicStructure, PhysicsError> {
        settings.validate()?;
        check_modules(positions, headings, settings.module_diameter)?;
        let n = positions.len();
        let max_payload = settings.max_payload_per_module * n as f64;
        check_scalars(wheel_radius, initial_pose, carried_payload, max_payload)?;
        let h = 1.0 / settings.motor_rate;
        let share = carried_payload / n as f64;
        let module_mass = settings.module_mass;
        let mut world = build_world(h);
        let pose = Pose::new(
            Vector::new(initial_pose[0], initial_pose[1]),
            initial_pose[2],
        );
        let mut builder = RigidBodyBuilder::dynamic().pose(pose).can_sleep(false);
        let payload_com = payload_centre(positions, settings.payload_offset);
        if carried_payload > 0.0 {
            builder = builder.additional_mass_properties(MassProperties::new(
                Vector::new(payload_com[0], payload_com[1]),
                carried_payload,
                footprint_inertia(positions, share, 0.5 * settings.module_diameter),
            ));
        }
        let body = world.insert_body(builder);
        let mut module_colliders = Vec::with_capacity(n);
        for r in positions {
            let collider = ColliderBuilder::ball(0.5 * settings.module_diameter)
                .translation(Vector::new(r[0], r[1]))
                .mass(module_mass)
                .friction(settings.contact_friction)
                .restitution(0.0);
            module_colliders.push(world.insert_collider(collider, Some(body)));
        }
        let object = match object {
            Some(spec) => Some(Self::insert_object(
                &mut world,
                spec,
                settings,
                positions,
                initial_pose,
            )?),
            None => None,
        };
        let (mass, inertia, com) = {
            let colliders = &world.colliders;
            let b = &mut world.bodies[body];
            b.recompute_mass_properties_from_colliders(colliders);
            let mp = &b.mass_properties().local_mprops;
            (
                mp.mass(),
                mp.principal_inertia(),
                [mp.local_com.x, mp.local_com.y],
            )
        };
        if object.is_none() {
            Self::drop_module_colliders(&mut world, body, &mut module_colliders);
        }
        let loads = WheelLoads::new(positions, settings.gravity * mass, com);
        let mut normal = vec![0.0; n];
        loads.at([0.0; 2], &mut normal);
        let docks = DockGraph::new(
            positions,
            &infer_docks(positions, settings.module_diameter, DOCK_TOLERANCE),
            settings.module_diameter,
            dock_stiffness(settings),
        )?;
        let e = docks.pairs.len();
        Ok(DynamicStructure {
            world,
            body,
            module_colliders,
            object,
            positions: positions.to_vec(),
            drive: headings
                .iter()
                .map(|&t| [math::cos(t), math::sin(t)])
                .collect(),
            radius: wheel_radius,
            settings: settings.clone(),
            motor: MotorModel::from_settings(settings),
            normal,
            loads,
            accel: [0.0; 2],
            module_mass,
            payload_share: share,
            mass,
            inertia,
            loops: vec![SpeedLoop::default(); n],
            omega: vec![0.0; n],
            voltage: vec![0.0; n],
            current: vec![0.0; n],
            grip: vec![Grip::Stick; n],
            docks,
            dock_failed: vec![false; e],
            dock_peak: vec![DockLoad::default(); e],
            dock_load: vec![DockLoad::default(); e],
            psi: initial_pose[2],
            h,
            totals: PhysicsTotals::default(),
            wheels: Vec::with_capacity(n),
            wrenches: vec![[0.0; 3]; n],
        })
    }

    /// With nothing to touch, the module colliders only carry mass: the body takes their mass
    /// properties as its own (an exact copy: rapier adds them to a zero mass, which returns them
    /// unchanged) and the colliders go, so a step skips the broad and narrow phases; with no
    /// contact to solve, the solver's constraint passes go too. The integration (rapier's
    /// substeps) is the same bit for bit.
    fn drop_module_colliders(
        world: &mut PhysicsWorld,
        body: RigidBodyHandle,
        colliders: &mut Vec<ColliderHandle>,
    ) {
        let own = world.bodies[body].mass_properties().local_mprops;
        world.bodies[body].set_additional_mass_properties(own, false);
        for c in colliders.drain(..) {
            world.remove_collider(c);
        }
        let set = &world.colliders;
        world.bodies[body].recompute_mass_properties_from_colliders(set);
        world.integration_parameters.num_internal_pgs_iterations = 0;
        world
            .integration_parameters
            .num_internal_stabilization_iterations = 0;
        debug_assert_eq!(world.bodies[body].mass_properties().local_mprops, own);
    }

    fn insert_object(
        world: &mut PhysicsWorld,
        spec: ObjectSpec,
        settings: &PhysicsSettings,
        positions: &[[f64; 2]],
        pose: [f64; 3],
    ) -> Result<ObjectBody, PhysicsError> {
        spec.validate()?;
        let (s, c) = math::sin_cos(pose[2]);
        for (i, r) in positions.iter().enumerate() {
            let p = [pose[0] + c * r[0] - s * r[1], pose[1] + s * r[0] + c * r[1]];
            if distance_to_object(&spec, p)
                < 0.5 * settings.module_diameter * (1.0 - DOCK_TOLERANCE)
            {
                return Err(PhysicsError::Object {
                    field: "pose".into(),
                    message: format!("the object overlaps module {i} at the start"),
                });
            }
        }
        let builder = match &spec.shape {
            ObjectShape::Cylinder { radius } => ColliderBuilder::ball(*radius),
            ObjectShape::Polygon { vertices } => {
                let pts: Vec<Vector> = vertices.iter().map(|v| Vector::new(v[0], v[1])).collect();
                ColliderBuilder::convex_hull(&pts).ok_or_else(|| PhysicsError::Object {
                    field: "shape.vertices".into(),
                    message: "no convex hull (degenerate polygon)".into(),
                })?
            }
        };
        let body_pose = Pose::new(Vector::new(spec.pose[0], spec.pose[1]), spec.pose[2]);
        let body = world.insert_body(RigidBodyBuilder::dynamic().pose(body_pose).can_sleep(false));
        let collider = world.insert_collider(
            builder
                .mass(spec.mass)
                .friction(settings.contact_friction)
                .restitution(0.0),
            Some(body),
        );
        let colliders = &world.colliders;
        let b = &mut world.bodies[body];
        b.recompute_mass_properties_from_colliders(colliders);
        let inertia = b.mass_properties().local_mprops.principal_inertia();
        Ok(ObjectBody {
            spec,
            body,
            collider,
            inertia,
        })
    }

    /// A plant for a formation that has headings: its positions, wheel radius, docks and module
    /// diameter (which overrides `settings.module_diameter`); the other arguments as in [`Self::new`].
    pub fn from_formation(
        formation: &Formation,
        settings: &PhysicsSettings,
        initial_pose: [f64; 3],
        carried_payload: f64,
        object: Option<ObjectSpec>,
    ) -> Result<DynamicStructure, PhysicsError> {
        let headings = formation
            .headings()
            .ok_or_else(|| PhysicsError::Structure {
                message: format!("formation \"{}\" has no wheel headings", formation.name),
            })?;
        let settings = PhysicsSettings {
            module_diameter: formation.module_diameter,
            ..settings.clone()
        };
        let docks: Vec<[usize; 2]> = formation.docks.iter().map(|&(a, b)| [a, b]).collect();
        Self::new(
            &formation.positions(),
            &headings,
            formation.wheel_radius,
            &settings,
            initial_pose,
            carried_payload,
            object,
        )?
        .with_docks(&docks)
    }

    /// Replaces the inferred docks by explicit pairs of module indices (e.g. a formation's `docks`).
    pub fn with_docks(mut self, pairs: &[[usize; 2]]) -> Result<DynamicStructure, PhysicsError> {
        self.docks = DockGraph::new(
            &self.positions,
            pairs,
            self.settings.module_diameter,
            dock_stiffness(&self.settings),
        )?;
        let e = self.docks.pairs.len();
        self.dock_failed = vec![false; e];
        self.dock_peak = vec![DockLoad::default(); e];
        self.dock_load = vec![DockLoad::default(); e];
        Ok(self)
    }

    /// Sets the body's twist: (v_x, v_y) m/s of the structure-frame origin and ψ̇ rad/s, structure frame.
    pub fn set_twist(&mut self, twist: [f64; 3]) {
        let b = &mut self.world.bodies[self.body];
        let (s, c) = math::sin_cos(b.rotation().angle());
        let v_origin = [c * twist[0] - s * twist[1], s * twist[0] + c * twist[1]];
        let arm = b.center_of_mass() - b.translation();
        let v_com = [
            v_origin[0] - twist[2] * arm.y,
            v_origin[1] + twist[2] * arm.x,
        ];
        b.set_linvel(Vector::new(v_com[0], v_com[1]), true);
        b.set_angvel(twist[2], true);
    }

    /// Pose (x m, y m, ψ rad unwrapped) of the structure-frame origin, world frame.
    pub fn pose(&self) -> [f64; 3] {
        let t = self.world.bodies[self.body].translation();
        [t.x, t.y, self.psi]
    }

    /// Twist in the structure frame: (v_x, v_y) m/s of the origin, ψ̇ rad/s.
    pub fn twist(&self) -> [f64; 3] {
        let b = &self.world.bodies[self.body];
        let v = b.velocity_at_point(b.translation());
        let (s, c) = math::sin_cos(b.rotation().angle());
        [c * v.x + s * v.y, -s * v.x + c * v.y, b.angvel()]
    }

    /// Object pose (x m, y m, angle rad), world frame, if there is an object.
    pub fn object_pose(&self) -> Option<[f64; 3]> {
        self.object.as_ref().map(|o| {
            let b = &self.world.bodies[o.body];
            let t = b.translation();
            [t.x, t.y, b.rotation().angle()]
        })
    }

    /// Current wheel speeds ω_i, rad/s.
    pub fn wheel_speeds(&self) -> &[f64] {
        &self.omega
    }

    /// Current armature currents I_i, A.
    pub fn currents(&self) -> &[f64] {
        &self.current
    }

    /// Voltages u_i applied in the last step, V.
    pub fn voltages(&self) -> &[f64] {
        &self.voltage
    }

    /// Cumulative totals of the run.
    pub fn totals(&self) -> &PhysicsTotals {
        &self.totals
    }

    /// Docked module pairs (a, b), in the order of [`Self::dock_loads`] and [`Self::dock_failed`].
    pub fn docks(&self) -> &[[usize; 2]] {
        &self.docks.pairs
    }

    /// Dock loads of the last step (tension N, bending moment N·m).
    pub fn dock_loads(&self) -> &[DockLoad] {
        &self.dock_load
    }

    /// Largest tension (N) and bending moment (N·m) each dock has carried so far.
    pub fn dock_peaks(&self) -> &[DockLoad] {
        &self.dock_peak
    }

    /// Which docks have failed (exceeded a magnet limit at least once).
    pub fn dock_failed(&self) -> &[bool] {
        &self.dock_failed
    }

    /// Wheel loads N_i of the last step (N, one per wheel): the spring model's, with the load
    /// transfer of the centre of mass's acceleration.
    pub fn wheel_loads(&self) -> &[f64] {
        &self.normal
    }

    /// Centre of mass, structure frame, m (it follows an off-centre payload).
    pub fn centre_of_mass(&self) -> [f64; 2] {
        self.loads.com()
    }

    /// Structure mass including the carried payload, kg.
    pub fn mass(&self) -> f64 {
        self.mass
    }

    /// Structure moment of inertia about its centre of mass, kg·m².
    pub fn inertia(&self) -> f64 {
        self.inertia
    }

    /// Kinetic energy of the structure body, J.
    pub fn body_kinetic_energy(&self) -> f64 {
        let b = &self.world.bodies[self.body];
        let v = b.linvel();
        0.5 * self.mass * (v.x * v.x + v.y * v.y) + 0.5 * self.inertia * b.angvel() * b.angvel()
    }

    /// Kinetic energy of the object, J (0 without one).
    pub fn object_kinetic_energy(&self) -> f64 {
        self.object.as_ref().map_or(0.0, |o| {
            let b = &self.world.bodies[o.body];
            let v = b.linvel();
            0.5 * o.spec.mass * (v.x * v.x + v.y * v.y) + 0.5 * o.inertia * b.angvel() * b.angvel()
        })
    }

    /// The physics (motor-loop) step, s.
    pub fn physics_step(&self) -> f64 {
        self.h
    }

    /// The settings the plant was built with.
    pub fn settings(&self) -> &PhysicsSettings {
        &self.settings
    }
}
