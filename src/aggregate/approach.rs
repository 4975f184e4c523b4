//! The approach stage: the assigned modules drive to their slots one at a time, in an order that
//! keeps the structure connected (each new module docks to one already in place; inner slots
//! first, then the nearest). Each module drives around the others and the object on an A* path
//! ([`super::plan`]), then straight in along the docking face normal (the sum of the normals of
//! the faces it docks to) for the last [`FINAL_APPROACH`], tracked by the module controller
//! ([`crate::control::module`]). It docks when it stops within the docking align range
//! ([`DOCK_ALIGN_RANGE`], paper Table I), the magnets pulling it onto the slot.

use super::assign::SlotPlan;
use super::place::Placement;
use super::plan::{self, ApproachPlan, Disk};
use super::timeline::Phase;
use super::world::World;
use super::{
    AggregateError, DockEvent, Stage, DOCK_ALIGN_RANGE, DOCK_STANDOFF, FINAL_APPROACH, SETTLE_TIME,
};
use crate::control::module::ModuleReference;
use crate::formation::{Formation, FACES};
use crate::math;
use crate::sim::ModuleSim;

/// One planned trip to a slot.
struct Trip {
    /// The slot.
    slot: usize,
    /// The slots already in place it docks to.
    partners: Vec<usize>,
    /// Free-space path from the module to the pre-docking point, m.
    path: Vec<[f64; 2]>,
    /// Unit vector from the slot to the pre-docking point (the final leg runs against it).
    dir: [f64; 2],
}

/// What the stage knows while it runs: the placement, the assignment and which slots are filled.
struct Progress<'p> {
    placement: &'p Placement,
    plan: &'p SlotPlan,
    /// `neighbours[s]`: the slots slot s docks to in the formation.
    neighbours: Vec<Vec<usize>>,
    /// `placed[s]`: slot s is filled.
    placed: Vec<bool>,
}

/// `v` scaled to unit length (None when it is shorter than 1 nm).
fn unit(v: [f64; 2]) -> Option<[f64; 2]> {
    let l = math::hypot(v[0], v[1]);
    (l > 1e-9).then(|| [v[0] / l, v[1] / l])
}

/// For every slot, the slots it docks to in `formation`.
fn neighbours(formation: &Formation) -> Vec<Vec<usize>> {
    (0..formation.len())
        .map(|s| {
            formation
                .docks
                .iter()
                .filter_map(|&(a, b)| {
                    if a == s {
                        Some(b)
                    } else if b == s {
                        Some(a)
                    } else {
                        None
                    }
                })
                .collect()
        })
        .collect()
}

impl Progress<'_> {
    /// The open slots that may be filled as number `order` (any for the first, else those next to
    /// a filled one), best first: nearest the middle (to the mm), then the shortest travel.
    fn candidates(&self, formation: &Formation, order: usize) -> Vec<usize> {
        let mut out: Vec<usize> = (0..formation.len())
            .filter(|&s| {
                !self.placed[s]
                    && (order == 0 || self.neighbours[s].iter().any(|&j| self.placed[j]))
            })
            .collect();
        let positions = formation.positions();
        out.sort_by(|&a, &b| {
            let ra = (math::hypot(positions[a][0], positions[a][1]) * 1e3).round();
            let rb = (math::hypot(positions[b][0], positions[b][1]) * 1e3).round();
            ra.total_cmp(&rb)
                .then(self.plan.distance(a).total_cmp(&self.plan.distance(b)))
                .then(a.cmp(&b))
        });
        out
    }

    /// The filled slots slot `s` docks to.
    fn partners(&self, s: usize) -> Vec<usize> {
        self.neighbours[s]
            .iter()
            .copied()
            .filter(|&j| self.placed[j])
            .collect()
    }

    /// Directions (unit vectors from slot `s` outwards) the final approach may come in along,
    /// preferred first: the summed face normal, each face normal; with no partner, radially
    /// outwards and towards the module at `here`; then every face direction of the object frame.
    fn directions(&self, s: usize, partners: &[usize], here: [f64; 2]) -> Vec<[f64; 2]> {
        let (g, slots, origin) = (
            self.placement.slots[s],
            &self.placement.slots,
            self.placement.origin,
        );
        let mut dirs: Vec<[f64; 2]> = Vec::new();
        let normals: Vec<[f64; 2]> = partners
            .iter()
            .filter_map(|&j| unit([g[0] - slots[j][0], g[1] - slots[j][1]]))
            .collect();
        if normals.len() > 1 {
            let sum = normals
                .iter()
                .fold([0.0, 0.0], |a, n| [a[0] + n[0], a[1] + n[1]]);
            dirs.extend(unit(sum));
        }
        dirs.extend(normals.iter().copied());
        if partners.is_empty() {
            dirs.extend(unit([g[0] - origin[0], g[1] - origin[1]]));
            dirs.extend(unit([here[0] - g[0], here[1] - g[1]]));
        }
        for k in 0..FACES {
            let a = origin[2] + k as f64 * std::f64::consts::TAU / FACES as f64;
            dirs.push([math::cos(a), math::sin(a)]);
        }
        dirs
    }

    /// Plans the trip of slot `s`'s module: the first direction whose final leg is clear and
    /// whose pre-docking point has a free-space path; otherwise why not.
    fn plan_trip(&self, world: &World, s: usize) -> Result<Trip, String> {
        let m = self.plan.module_of_slot[s];
        let (d, origin) = (world.diameter(), self.placement.origin);
        let g = self.placement.slots[s];
        let object_disk = Disk {
            centre: [origin[0], origin[1]],
            radius: 0.5 * d + world.object.outer_radius(),
        };
        let obstacles: Vec<Disk> = (0..world.poses.len())
            .filter(|&k| k != m)
            .map(|k| Disk {
                centre: [world.poses[k][0], world.poses[k][1]],
                radius: d,
            })
            .chain(std::iter::once(object_disk))
            .collect();
        let here = [world.poses[m][0], world.poses[m][1]];
        let partners = self.partners(s);
        let mut why = String::from("every final approach along a docking face normal is blocked");
        for dir in self.directions(s, &partners, here) {
            let pre = [
                g[0] + FINAL_APPROACH * dir[0],
                g[1] + FINAL_APPROACH * dir[1],
            ];
            if plan::segment_clearance(pre, g, &obstacles) < -1e-9 {
                continue;
            }
            match plan::plan_path(here, pre, &obstacles, world.settings.margin) {
                Some(path) => {
                    return Ok(Trip {
                        slot: s,
                        partners,
                        path,
                        dir,
                    })
                }
                None => {
                    why = format!(
                        "no collision-free path from ({:.3}, {:.3}) to the pre-docking point ({:.3}, {:.3})",
                        here[0], here[1], pre[0], pre[1]
                    );
                }
            }
        }
        Err(why)
    }

    /// The trip of the `order`-th module: the best candidate slot that can be reached.
    fn next_trip(&self, world: &World, order: usize) -> Result<Trip, AggregateError> {
        let mut first_failure: Option<(usize, String)> = None;
        for s in self.candidates(world.formation, order) {
            match self.plan_trip(world, s) {
                Ok(trip) => return Ok(trip),
                Err(why) => {
                    first_failure.get_or_insert((s, why));
                }
            }
        }
        let (s, reason) =
            first_failure.unwrap_or((0, "no open slot next to the placed ones".into()));
        Err(AggregateError::Unreachable {
            slot: self.placement.slot_ids[s].clone(),
            module: world.ids[self.plan.module_of_slot[s]].clone(),
            reason,
        })
    }

    /// Drives the module of `trip` to its slot under the module controller, recording every
    /// step, and docks it: the `order`-th trip.
    fn drive(
        &mut self,
        world: &mut World,
        trip: Trip,
        order: usize,
    ) -> Result<DockEvent, AggregateError> {
        let (s, dir) = (trip.slot, trip.dir);
        let m = self.plan.module_of_slot[s];
        let g = self.placement.slots[s];
        let stop = [g[0] + DOCK_STANDOFF * dir[0], g[1] + DOCK_STANDOFF * dir[1]];
        let reference = ApproachPlan::new(world.poses[m][2], &trip.path, stop);
        let t_start = world.t;
        follow(world, m, &reference);
        let ids = &self.placement.slot_ids;
        let miss = math::hypot(world.poses[m][0] - g[0], world.poses[m][1] - g[1]);
        if miss > DOCK_ALIGN_RANGE {
            return Err(AggregateError::DockFailed {
                module: world.ids[m].clone(),
                slot: ids[s].clone(),
                distance: miss,
            });
        }
        self.placed[s] = true;
        let partner_modules: Vec<usize> = trip
            .partners
            .iter()
            .map(|&j| self.plan.module_of_slot[j])
            .collect();
        world.dock(m, g, &partner_modules);
        Ok(DockEvent {
            order,
            module: world.ids[m].clone(),
            slot: ids[s].clone(),
            docked_to: trip.partners.iter().map(|&j| ids[j].clone()).collect(),
            approach_heading: math::atan2(-dir[1], -dir[0]),
            start: t_start,
            final_approach: t_start + reference.final_leg_start,
            docked: world.t,
            path_length: reference.length,
            snap_distance: miss,
        })
    }
}

/// Module `m` follows `reference` under the module controller until it has settled, every step
/// recorded (as the final approach once the reference is on its last leg).
fn follow(world: &mut World, m: usize, reference: &ApproachPlan) {
    let dt = world.settings.dt;
    let mut sim = ModuleSim::new(
        world.poses[m],
        world.settings.controller,
        world.delay_steps(),
    );
    let n_steps = ((reference.duration() + SETTLE_TIME) / dt).ceil() as usize;
    let t_start = world.t;
    for k in 0..n_steps {
        let local = k as f64 * dt;
        sim.step(&reference.at(local), dt);
        world.poses[m] = sim.pose();
        world.t = t_start + (k + 1) as f64 * dt;
        world.steps += 1;
        let phase = if local >= reference.final_leg_start {
            Phase::Dock
        } else {
            Phase::Approach
        };
        world.record(phase, Some(m));
    }
}

/// Runs the approach stage from the world at t = 0 (recorded as the first frame): every slot of
/// `placement` filled by its module of `plan`; returns the trips in docking order.
pub fn approach(
    world: &mut World,
    placement: &Placement,
    plan: &SlotPlan,
) -> Result<Vec<DockEvent>, AggregateError> {
    world.record(Phase::Approach, None);
    let n_slots = world.formation.len();
    let mut progress = Progress {
        placement,
        plan,
        neighbours: neighbours(world.formation),
        placed: vec![false; n_slots],
    };
    let mut docking = Vec::with_capacity(n_slots);
    for order in 0..n_slots {
        let trip = progress.next_trip(world, order)?;
        docking.push(progress.drive(world, trip, order)?);
    }
    world.close_stage(Stage::Approach, world.t);
    Ok(docking)
}
