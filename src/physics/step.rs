//! One control period: round(dt·motor_rate) motor-loop steps, each a traction solve, a rapier
//! step, the energy bookkeeping and the dock check.
//!
//! Order inside a step of h = 1/motor_rate (2 ms at the paper's 500 Hz):
//! 1. each wheel's PI loop samples its speed and sets a voltage, held for the step;
//! 2. the wheel–ground forces are solved implicitly with the motors and the body (`traction.rs`);
//! 3. they are applied to the rapier body at the wheels (with the object's ground friction),
//!    and rapier integrates both bodies and resolves their contacts;
//! 4. the wheels take their end-of-step speeds, the ledger adds the step's energies, the
//!    dock loads are computed from the wheel, contact and inertial forces.
//!
//! A dock that exceeds a magnet limit is marked failed and counted once; the structure is kept
//! rigid afterwards (the run is flagged, not re-simulated as two bodies).

use crate::math;
use rapier2d_f64::math::Vector;

use super::ledger::{DynamicStep, PeriodFigures};
use super::object::ground_friction;
use super::structure::DynamicStructure;
use super::traction::{self, Grip, TractionSolution, WheelContact};
use super::PhysicsError;

/// Per-period sums.
#[derive(Default)]
struct Period {
    speed_sum: Vec<f64>,
    electrical: f64,
    copper: f64,
    max_current: f64,
    max_slip: f64,
    slipped: usize,
    wheel_substeps: usize,
    failures: usize,
}

fn dot3(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn rotate(v: [f64; 2], s: f64, c: f64) -> [f64; 2] {
    [c * v[0] - s * v[1], s * v[0] + c * v[1]]
}

/// A body's state: pose (x, y, angle), centre of mass (world), COM velocity and angular velocity.
#[derive(Clone, Copy)]
struct BodyState {
    origin: [f64; 2],
    angle: f64,
    /// (sin, cos) of `angle`, by [`math::sin_cos`] (once per state, for every wheel).
    turn: (f64, f64),
    com: [f64; 2],
    twist: [f64; 3],
}

/// World position, drive and lateral directions of the wheel at `r` (structure frame) driving along `drive`.
fn wheel_frame(st: &BodyState, r: [f64; 2], drive: [f64; 2]) -> ([f64; 2], [f64; 2], [f64; 2]) {
    let (s, c) = st.turn;
    let arm = rotate(r, s, c);
    let e = rotate(drive, s, c);
    (
        [st.origin[0] + arm[0], st.origin[1] + arm[1]],
        e,
        [-e[1], e[0]],
    )
}

impl DynamicStructure {
    /// Runs one control period of `dt_control` s with these wheel-speed setpoints (rad/s, one per module).
    ///
    /// Takes round(dt_control · motor_rate) physics steps; `dt_control` must be a whole number
    /// (≥ 1) of motor periods.
    pub fn advance(
        &mut self,
        setpoints: &[f64],
        dt_control: f64,
    ) -> Result<DynamicStep, PhysicsError> {
        let n = self.positions.len();
        if setpoints.len() != n {
            return Err(PhysicsError::Input {
                message: format!("{} setpoints for {n} wheels", setpoints.len()),
            });
        }
        if setpoints.iter().any(|w| !w.is_finite()) {
            return Err(PhysicsError::Input {
                message: format!("setpoints {setpoints:?} must be finite"),
            });
        }
        let steps = self
            .settings
            .motor_steps(dt_control)
            .map_err(|message| PhysicsError::Input { message })?;
        let mut period = Period {
            speed_sum: vec![0.0; n],
            ..Period::default()
        };
        let start = self.totals.energy;
        for _ in 0..steps {
            self.substep(setpoints, &mut period);
        }
        let k = steps as f64;
        Ok(DynamicStep {
            pose: self.pose(),
            twist: self.twist(),
            wheel_speeds: period.speed_sum.iter().map(|s| s / k).collect(),
            figures: PeriodFigures {
                electrical_energy: period.electrical,
                copper_loss: period.copper,
                max_current: period.max_current,
                max_slip_speed: period.max_slip,
                slipped_wheel_substeps: period.slipped,
                wheel_substeps: period.wheel_substeps,
                dock_failures: period.failures,
                energy: self.totals.energy.since(&start),
            },
            object_pose: self.object_pose(),
        })
    }

    fn body_state(&self) -> BodyState {
        let b = &self.world.bodies[self.body];
        let (t, com, v) = (b.translation(), b.center_of_mass(), b.linvel());
        let angle = b.rotation().angle();
        BodyState {
            origin: [t.x, t.y],
            angle,
            turn: math::sin_cos(angle),
            com: [com.x, com.y],
            twist: [v.x, v.y, b.angvel()],
        }
    }

    /// The wheels' contacts for the traction solve, after their PI loops set the voltages.
    fn prepare_wheels(&mut self, setpoints: &[f64], st: &BodyState) {
        let s = &self.settings;
        let h = self.h;
        // Load transfer: the last step's acceleration at the centre of mass's height.
        let lean = s.com_height / s.gravity;
        self.loads.at(
            [-lean * self.accel[0], -lean * self.accel[1]],
            &mut self.normal,
        );
        self.wheels.clear();
        for (i, &setpoint) in setpoints.iter().enumerate() {
            let (p, e, nrm) = wheel_frame(st, self.positions[i], self.drive[i]);
            let a = [p[0] - st.com[0], p[1] - st.com[1]];
            let drive = [e[0], e[1], a[0] * e[1] - a[1] * e[0]];
            let lateral = [nrm[0], nrm[1], a[0] * nrm[1] - a[1] * nrm[0]];
            let u = self.loops[i].voltage(
                setpoint,
                self.omega[i],
                h,
                s.speed_kp,
                s.speed_ki,
                s.supply_voltage,
            );
            self.voltage[i] = u;
            let limit = s.wheel_friction * self.normal[i];
            let lateral_speed = dot3(lateral, st.twist);
            self.wheels.push(WheelContact {
                drive,
                lateral,
                limit,
                stiffness: s.traction_stiffness * self.normal[i],
                lateral_damping: s.rolling_resistance * self.normal[i]
                    / math::hypot(lateral_speed, s.rolling_speed_scale),
                free_speed: self.motor.free_speed(self.omega[i], u, h),
                compliance: self.motor.compliance(self.radius, h),
            });
        }
    }

    /// Puts the wheel forces on the structure and the ground friction on the object.
    fn apply_forces(&mut self, sol: &TractionSolution, st: &BodyState) -> ([f64; 2], f64) {
        let b = &mut self.world.bodies[self.body];
        b.reset_forces(true);
        b.reset_torques(true);
        for (i, (&r, &drive)) in self.positions.iter().zip(&self.drive).enumerate() {
            let (p, e, nrm) = wheel_frame(st, r, drive);
            let (f, l) = (sol.traction[i], sol.lateral[i]);
            let force = Vector::new(f * e[0] + l * nrm[0], f * e[1] + l * nrm[1]);
            b.add_force_at_point(force, Vector::new(p[0], p[1]), true);
        }
        let Some(o) = &self.object else {
            return ([0.0; 2], 0.0);
        };
        let ob = &mut self.world.bodies[o.body];
        let v = ob.linvel();
        let (force, torque) = ground_friction(
            &o.spec,
            self.settings.gravity,
            [v.x, v.y],
            ob.angvel(),
            o.inertia,
            self.settings.object_speed_scale,
            self.h,
        );
        ob.reset_forces(true);
        ob.reset_torques(true);
        ob.add_force(Vector::new(force[0], force[1]), true);
        ob.add_torque(torque, true);
        (force, torque)
    }

    /// One motor-loop / physics step.
    fn substep(&mut self, setpoints: &[f64], period: &mut Period) {
        let before = self.body_state();
        self.prepare_wheels(setpoints, &before);
        let mass = [self.mass, self.mass, self.inertia];
        let sol = traction::solve(
            &self.wheels,
            &mut self.grip,
            mass,
            before.twist,
            self.h,
            self.radius,
        );
        let (friction, friction_torque) = self.apply_forces(&sol, &before);
        self.world.step();
        let after = self.body_state();
        self.account_wheels(&sol, &after, period);
        self.account_body(&before, &after);
        if let Some(o) = &self.object {
            let b = &self.world.bodies[o.body];
            let v = b.linvel();
            self.totals.energy.object_friction -=
                (friction[0] * v.x + friction[1] * v.y + friction_torque * b.angvel()) * self.h;
        }
        self.check_docks(&sol, &before, &after, period);
        let mut turn = after.angle - before.angle;
        turn -= std::f64::consts::TAU * (turn / std::f64::consts::TAU).round();
        self.psi += turn;
        self.totals.time += self.h;
        self.totals.substeps += 1;
    }

    /// The wheels' end-of-step speeds, currents, slip and the energy ledger.
    fn account_wheels(&mut self, sol: &TractionSolution, after: &BodyState, period: &mut Period) {
        let h = self.h;
        let m = self.motor;
        let r = self.radius;
        let ledger = &mut self.totals.energy;
        for (i, w) in self.wheels.iter().enumerate() {
            let (u, old, new) = (self.voltage[i], self.omega[i], sol.wheel_speed[i]);
            let current = m.current(u, new);
            let (f, l) = (sol.traction[i], sol.lateral[i]);
            let ground = dot3(w.drive, after.twist);
            let slip = r * new - ground;
            let electrical = u * current * h;
            let copper = current * current * m.resistance * h;
            ledger.electrical += electrical;
            ledger.copper += copper;
            ledger.gearbox += (1.0 - m.efficiency) * m.constant * m.gear_ratio * current * new * h;
            ledger.viscous += m.viscous * new * new * h;
            ledger.wheel_kinetic += 0.5 * m.inertia * (new * new - old * old);
            ledger.wheel_numerical += 0.5 * m.inertia * (new - old) * (new - old);
            ledger.slip += f * slip * h;
            ledger.traction_work += f * ground * h;
            ledger.lateral_loss -= l * dot3(w.lateral, after.twist) * h;
            period.electrical += electrical;
            period.copper += copper;
            period.max_current = period.max_current.max(current.abs());
            period.max_slip = period.max_slip.max(slip.abs());
            period.speed_sum[i] += new;
            if self.grip[i] != Grip::Stick {
                period.slipped += 1;
            }
            self.omega[i] = new;
            self.current[i] = current;
        }
        let n = self.wheels.len();
        period.wheel_substeps += n;
        let t = &mut self.totals;
        t.wheel_substeps += n;
        t.slipped_wheel_substeps += self.grip.iter().filter(|g| **g != Grip::Stick).count();
        t.max_current = t.max_current.max(period.max_current);
        t.max_slip_speed = t.max_slip_speed.max(period.max_slip);
    }

    /// The structure body's kinetic-energy change and integrator dissipation of the step.
    fn account_body(&mut self, before: &BodyState, after: &BodyState) {
        let mass = [self.mass, self.mass, self.inertia];
        let ledger = &mut self.totals.energy;
        for ((m, v0), v1) in mass.iter().zip(before.twist).zip(after.twist) {
            ledger.body_kinetic += 0.5 * m * (v1 * v1 - v0 * v0);
            ledger.body_numerical += 0.5 * m * (v1 - v0) * (v1 - v0);
        }
    }

    /// Contact forces of the object on each module: world force (N) and moment about the module centre (N·m).
    pub(super) fn contact_wrenches(&self, out: &mut [[f64; 3]]) {
        for w in out.iter_mut() {
            *w = [0.0; 3];
        }
        let Some(o) = &self.object else { return };
        let np = &self.world.narrow_phase;
        for (j, &mc) in self.module_colliders.iter().enumerate() {
            let Some(pair) = np.contact_pair(o.collider, mc) else {
                continue;
            };
            let module_first = pair.collider1 == mc;
            let centre = self.world.colliders[mc].translation();
            for m in pair.manifolds() {
                // The solver pushes collider 1 along −normal; friction acts along its +90° turn.
                let dir = [-m.data.normal.x, -m.data.normal.y];
                let tangent = [-dir[1], dir[0]];
                for pt in &m.points {
                    let (jn, jt) = (pt.data.impulse, pt.data.tangent_impulse[0]);
                    let mut f = [
                        (jn * dir[0] + jt * tangent[0]) / self.h,
                        (jn * dir[1] + jt * tangent[1]) / self.h,
                    ];
                    let (col, local) = if module_first {
                        (pair.collider1, pt.local_p1)
                    } else {
                        f = [-f[0], -f[1]];
                        (pair.collider2, pt.local_p2)
                    };
                    let p = self.world.colliders[col].position().transform_point(local);
                    let arm = [p.x - centre.x, p.y - centre.y];
                    out[j][0] += f[0];
                    out[j][1] += f[1];
                    out[j][2] += arm[0] * f[1] - arm[1] * f[0];
                }
            }
        }
    }

    /// Node wrenches of the modules (structure frame) and the dock loads; marks failed docks.
    fn check_docks(
        &mut self,
        sol: &TractionSolution,
        before: &BodyState,
        after: &BodyState,
        period: &mut Period,
    ) {
        let mut wrenches = std::mem::take(&mut self.wrenches);
        self.contact_wrenches(&mut wrenches);
        let h = self.h;
        let (s, c) = after.turn;
        let to_structure = |v: [f64; 2]| [c * v[0] + s * v[1], -s * v[0] + c * v[1]];
        let acc = to_structure([
            (after.twist[0] - before.twist[0]) / h,
            (after.twist[1] - before.twist[1]) / h,
        ]);
        let alpha = (after.twist[2] - before.twist[2]) / h;
        let spin = after.twist[2];
        let com = {
            let d = [
                after.com[0] - after.origin[0],
                after.com[1] - after.origin[1],
            ];
            to_structure(d)
        };
        self.accel = acc;
        let (m, p) = (self.module_mass, self.payload_share);
        let offset = self.settings.payload_offset;
        let rho = 0.5 * self.settings.module_diameter;
        let own_inertia = 0.5 * (m + p) * rho * rho;
        // Acceleration of the body point at structure-frame `r`.
        let point = |r: [f64; 2]| {
            let arm = [r[0] - com[0], r[1] - com[1]];
            [
                acc[0] - alpha * arm[1] - spin * spin * arm[0],
                acc[1] + alpha * arm[0] - spin * spin * arm[1],
            ]
        };
        for (j, w) in wrenches.iter_mut().enumerate() {
            let contact = to_structure([w[0], w[1]]);
            let e = self.drive[j];
            let (f, l) = (sol.traction[j], sol.lateral[j]);
            let r = self.positions[j];
            let a = point(r);
            // The module's payload share rides at r + offset: its inertial force and moment.
            let q = point([r[0] + offset[0], r[1] + offset[1]]);
            let load = [-p * q[0], -p * q[1]];
            *w = [
                f * e[0] - l * e[1] + contact[0] - m * a[0] + load[0],
                f * e[1] + l * e[0] + contact[1] - m * a[1] + load[1],
                w[2] - own_inertia * alpha + offset[0] * load[1] - offset[1] * load[0],
            ];
        }
        self.docks.loads(&wrenches, &mut self.dock_load);
        self.wrenches = wrenches;
        let (tension_limit, torque_limit) = (
            self.settings.dock_tensile_limit,
            self.settings.dock_shear_torque_limit,
        );
        for (k, load) in self.dock_load.iter().enumerate() {
            let peak = &mut self.dock_peak[k];
            peak.tension = peak.tension.max(load.tension);
            peak.shear_torque = peak.shear_torque.max(load.shear_torque);
            if !self.dock_failed[k]
                && (load.tension > tension_limit || load.shear_torque > torque_limit)
            {
                self.dock_failed[k] = true;
                period.failures += 1;
                self.totals.dock_failures += 1;
            }
        }
    }
}
