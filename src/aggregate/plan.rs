//! Approach planning for one lone module among fixed obstacles, and the reference it tracks.
//!
//! The free-space part is A* (`pathfinding`) on a grid over the working area, the path then
//! shortened by line-of-sight; every point keeps at least `margin` of clearance from the obstacles,
//! except near the start and the goal: within [`TAPER`] of them only no overlap is required, and
//! the margin is reached linearly at twice that distance, so a module parked against others (or
//! a pre-docking point beside the structure) can be left and reached. The reference turns the wheel on the spot at each corner (a steerable wheel
//! can, without moving the base) and drives each straight leg with a trapezoidal speed profile,
//! so the tracked path stays on the planned polyline up to the small tracking error.

use crate::math;
use pathfinding::prelude::astar;

use super::object::segment_distance;
use crate::control::module::{ModuleReference, UnicycleReference};
use crate::trajectory::wrap_angle;

/// Cruise speed along free-space legs, m/s (68 % of v_max = 0.073 m/s: room for the feedback).
pub const CRUISE_SPEED: f64 = 0.05;
/// Speed of the final approach to the docking face, m/s.
pub const DOCK_SPEED: f64 = 0.02;
/// Acceleration of the speed profiles, m/s².
pub const ACCELERATION: f64 = 0.05;
/// Steering rate of the on-the-spot turns, rad/s (two thirds of the module's steering limit).
pub const TURN_RATE: f64 = 1.0;

/// Distance from the start and the goal within which only no overlap is required, m.
pub const TAPER: f64 = 0.05;

/// A disk the moving module's centre must stay out of: clearance = |p − centre| − radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disk {
    /// Centre, m (world).
    pub centre: [f64; 2],
    /// Radius, m.
    pub radius: f64,
}

/// Smallest clearance of point `p` (m) from `obstacles`, m (+∞ without obstacles).
pub fn clearance(p: [f64; 2], obstacles: &[Disk]) -> f64 {
    obstacles
        .iter()
        .map(|d| math::hypot(p[0] - d.centre[0], p[1] - d.centre[1]) - d.radius)
        .fold(f64::INFINITY, f64::min)
}

/// Smallest clearance along segment ab from `obstacles`, m (exact for disks).
pub fn segment_clearance(a: [f64; 2], b: [f64; 2], obstacles: &[Disk]) -> f64 {
    obstacles
        .iter()
        .map(|d| segment_distance(d.centre, a, b) - d.radius)
        .fold(f64::INFINITY, f64::min)
}

struct Space<'a> {
    obstacles: &'a [Disk],
    start: [f64; 2],
    goal: [f64; 2],
    margin: f64,
}

impl Space<'_> {
    fn required(&self, p: [f64; 2]) -> f64 {
        let ds = math::hypot(p[0] - self.start[0], p[1] - self.start[1]);
        let dg = math::hypot(p[0] - self.goal[0], p[1] - self.goal[1]);
        self.margin * ((ds.min(dg) - TAPER) / TAPER).clamp(0.0, 1.0)
    }

    fn free(&self, p: [f64; 2]) -> bool {
        clearance(p, self.obstacles) >= self.required(p) - 1e-12
    }

    /// Whether the segment ab is free, sampled every `step` m (both ends included).
    fn segment_free(&self, a: [f64; 2], b: [f64; 2], step: f64) -> bool {
        let len = math::hypot(b[0] - a[0], b[1] - a[1]);
        // Fast accept: the whole segment clears the margin.
        if segment_clearance(a, b, self.obstacles) >= self.margin {
            return true;
        }
        let k = (len / step).ceil().max(1.0) as usize;
        (0..=k).all(|i| {
            let s = i as f64 / k as f64;
            self.free([a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])])
        })
    }
}

/// A collision-free polyline from `start` to `goal` (m) among `obstacles`, keeping `margin` (m) of
/// clearance where possible; None when the goal cannot be reached.
pub fn plan_path(
    start: [f64; 2],
    goal: [f64; 2],
    obstacles: &[Disk],
    margin: f64,
) -> Option<Vec<[f64; 2]>> {
    let space = Space {
        obstacles,
        start,
        goal,
        margin,
    };
    if clearance(goal, obstacles) < 0.0 || clearance(start, obstacles) < -1e-9 {
        return None;
    }
    let fine = 0.002;
    if space.segment_free(start, goal, fine) {
        return Some(vec![start, goal]);
    }
    // The grid: the box around start, goal and obstacles, with room to go round them.
    let pad = obstacles.iter().map(|d| d.radius).fold(0.0, f64::max) + 2.0 * margin + 0.1;
    let (mut lo, mut hi) = (
        [start[0].min(goal[0]), start[1].min(goal[1])],
        [start[0].max(goal[0]), start[1].max(goal[1])],
    );
    for d in obstacles {
        lo = [lo[0].min(d.centre[0]), lo[1].min(d.centre[1])];
        hi = [hi[0].max(d.centre[0]), hi[1].max(d.centre[1])];
    }
    lo = [lo[0] - pad, lo[1] - pad];
    hi = [hi[0] + pad, hi[1] + pad];
    let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]);
    let h = (extent / 400.0).max(0.005);
    let nx = ((hi[0] - lo[0]) / h).ceil() as i64 + 1;
    let ny = ((hi[1] - lo[1]) / h).ceil() as i64 + 1;
    let point = |c: (i64, i64)| [lo[0] + c.0 as f64 * h, lo[1] + c.1 as f64 * h];
    let mut free = vec![None::<bool>; (nx * ny) as usize];
    let mut is_free = |c: (i64, i64)| -> bool {
        if c.0 < 0 || c.1 < 0 || c.0 >= nx || c.1 >= ny {
            return false;
        }
        let k = (c.1 * nx + c.0) as usize;
        *free[k].get_or_insert_with(|| space.free(point(c)))
    };
    // Entry and exit nodes: the nearest free grid nodes reachable in a straight line.
    let near = |p: [f64; 2]| -> Vec<(i64, i64)> {
        let (i, j) = (
            ((p[0] - lo[0]) / h).floor() as i64,
            ((p[1] - lo[1]) / h).floor() as i64,
        );
        let mut v: Vec<(i64, i64)> = (-1..=2)
            .flat_map(|a| (-1..=2).map(move |b| (i + a, j + b)))
            .collect();
        v.sort_by(|a, b| {
            let (pa, pb) = (point(*a), point(*b));
            math::hypot(pa[0] - p[0], pa[1] - p[1])
                .total_cmp(&math::hypot(pb[0] - p[0], pb[1] - p[1]))
        });
        v
    };
    let entry = near(start)
        .into_iter()
        .find(|&c| is_free(c) && space.segment_free(start, point(c), fine))?;
    let exits: Vec<(i64, i64)> = near(goal)
        .into_iter()
        .filter(|&c| is_free(c) && space.segment_free(point(c), goal, fine))
        .collect();
    if exits.is_empty() {
        return None;
    }
    let target = exits[0];
    let (cells, _) = astar(
        &entry,
        |&(i, j)| {
            let mut out = Vec::with_capacity(8);
            for (di, dj, cost) in [
                (1, 0, 1000u64),
                (-1, 0, 1000),
                (0, 1, 1000),
                (0, -1, 1000),
                (1, 1, 1414),
                (1, -1, 1414),
                (-1, 1, 1414),
                (-1, -1, 1414),
            ] {
                let c = (i + di, j + dj);
                if is_free(c) {
                    out.push((c, cost));
                }
            }
            out
        },
        |&(i, j)| {
            let (dx, dy) = ((i - target.0).unsigned_abs(), (j - target.1).unsigned_abs());
            1000 * dx.max(dy) + 414 * dx.min(dy)
        },
        |&c| c == target,
    )?;
    let mut raw = Vec::with_capacity(cells.len() + 2);
    raw.push(start);
    raw.extend(cells.iter().map(|&c| point(c)));
    raw.push(goal);
    // Line-of-sight shortening: from each kept point jump to the farthest visible one.
    let step = (0.5 * h).min(0.005);
    let mut path = vec![start];
    let mut i = 0;
    while i < raw.len() - 1 {
        let mut j = raw.len() - 1;
        while j > i + 1 && !space.segment_free(raw[i], raw[j], step) {
            j -= 1;
        }
        path.push(raw[j]);
        i = j;
    }
    Some(path)
}

/// One piece of a module's reference.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Piece {
    /// Turn the wheel on the spot at `at` from `from` to `to` (rad, continuous) at [`TURN_RATE`].
    Turn { at: [f64; 2], from: f64, to: f64 },
    /// Drive straight from `from` to `to` (m) with peak speed `speed` (m/s) and [`ACCELERATION`].
    Drive {
        from: [f64; 2],
        to: [f64; 2],
        speed: f64,
        heading: f64,
    },
}

impl Piece {
    fn duration(&self) -> f64 {
        match *self {
            Piece::Turn { from, to, .. } => (to - from).abs() / TURN_RATE,
            Piece::Drive {
                from, to, speed, ..
            } => {
                let len = math::hypot(to[0] - from[0], to[1] - from[1]);
                let a = ACCELERATION;
                if len >= speed * speed / a {
                    len / speed + speed / a
                } else {
                    2.0 * (len / a).sqrt()
                }
            }
        }
    }

    fn at(&self, tau: f64) -> UnicycleReference {
        match *self {
            Piece::Turn { at, from, to } => {
                let total = (to - from).abs() / TURN_RATE;
                let tau = tau.clamp(0.0, total);
                let sign = (to - from).signum();
                let moving = tau < total;
                UnicycleReference {
                    x: at[0],
                    y: at[1],
                    theta: from + sign * TURN_RATE * tau,
                    v: 0.0,
                    omega: if moving { sign * TURN_RATE } else { 0.0 },
                }
            }
            Piece::Drive {
                from,
                to,
                speed,
                heading,
            } => {
                let len = math::hypot(to[0] - from[0], to[1] - from[1]);
                let a = ACCELERATION;
                let (peak, t_acc, total) = if len >= speed * speed / a {
                    (speed, speed / a, len / speed + speed / a)
                } else {
                    let p = (len * a).sqrt();
                    (p, p / a, 2.0 * p / a)
                };
                let tau = tau.clamp(0.0, total);
                let (s, v) = if tau < t_acc {
                    (0.5 * a * tau * tau, a * tau)
                } else if tau <= total - t_acc {
                    (0.5 * a * t_acc * t_acc + peak * (tau - t_acc), peak)
                } else {
                    let r = total - tau;
                    (len - 0.5 * a * r * r, a * r)
                };
                let f = if len > 0.0 { s / len } else { 0.0 };
                UnicycleReference {
                    x: from[0] + f * (to[0] - from[0]),
                    y: from[1] + f * (to[1] - from[1]),
                    theta: heading,
                    v,
                    omega: 0.0,
                }
            }
        }
    }
}

/// A module's approach reference: turn, drive, turn, drive, ... ending at rest at the goal.
#[derive(Debug, Clone, PartialEq)]
pub struct ApproachPlan {
    pieces: Vec<(f64, Piece)>,
    duration: f64,
    /// Time at which the final (docking) leg starts, s from the plan's start.
    pub final_leg_start: f64,
    /// Length of the whole path, m.
    pub length: f64,
}

impl ApproachPlan {
    /// A plan from `heading` (rad) along `path` (free-space legs at [`CRUISE_SPEED`]) and then the
    /// final leg from the last point of `path` to `goal` at [`DOCK_SPEED`].
    pub fn new(heading: f64, path: &[[f64; 2]], goal: [f64; 2]) -> ApproachPlan {
        let mut pieces = Vec::new();
        let mut t = 0.0;
        let mut theta = heading;
        let mut length = 0.0;
        let mut final_leg_start = 0.0;
        let mut legs: Vec<([f64; 2], [f64; 2], f64)> = path
            .windows(2)
            .map(|w| (w[0], w[1], CRUISE_SPEED))
            .collect();
        if let Some(&last) = path.last() {
            legs.push((last, goal, DOCK_SPEED));
        }
        let n_legs = legs.len();
        for (k, (a, b, speed)) in legs.into_iter().enumerate() {
            let len = math::hypot(b[0] - a[0], b[1] - a[1]);
            if k + 1 == n_legs {
                final_leg_start = t;
            }
            if len < 1e-9 {
                continue;
            }
            let dir = math::atan2(b[1] - a[1], b[0] - a[0]);
            let to = theta + wrap_angle(dir - theta);
            if (to - theta).abs() > 1e-12 {
                let p = Piece::Turn {
                    at: a,
                    from: theta,
                    to,
                };
                pieces.push((t, p));
                t += p.duration();
            }
            theta = to;
            if k + 1 == n_legs {
                final_leg_start = t;
            }
            let p = Piece::Drive {
                from: a,
                to: b,
                speed,
                heading: theta,
            };
            pieces.push((t, p));
            t += p.duration();
            length += len;
        }
        ApproachPlan {
            pieces,
            duration: t,
            final_leg_start,
            length,
        }
    }

    /// A turn on the spot at `at` (m) from `from` to `to` (rad, continuous).
    pub fn turn(at: [f64; 2], from: f64, to: f64) -> ApproachPlan {
        let p = Piece::Turn { at, from, to };
        ApproachPlan {
            duration: p.duration(),
            pieces: vec![(0.0, p)],
            final_leg_start: 0.0,
            length: 0.0,
        }
    }

    /// Duration until the reference comes to rest at the goal, s.
    pub fn duration(&self) -> f64 {
        self.duration
    }
}

impl ModuleReference for ApproachPlan {
    /// The reference at `t` s from the plan's start (at rest at the goal after the end).
    fn at(&self, t: f64) -> UnicycleReference {
        let k = self
            .pieces
            .partition_point(|(t0, _)| *t0 <= t)
            .saturating_sub(1);
        match self.pieces.get(k) {
            Some((t0, p)) => p.at(t - t0),
            None => UnicycleReference {
                x: 0.0,
                y: 0.0,
                theta: 0.0,
                v: 0.0,
                omega: 0.0,
            },
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_path_goes_round_a_wall_of_disks_with_the_margin() {
        // A wall of disks across the straight line from (−0.5, 0) to (0.5, 0).
        let wall: Vec<Disk> = (0..7)
            .map(|k| Disk {
                centre: [0.0, -0.3 + 0.1 * k as f64],
                radius: 0.1,
            })
            .collect();
        let (s, g) = ([-0.5, 0.0], [0.5, 0.0]);
        let path = plan_path(s, g, &wall, 0.02).unwrap();
        assert_eq!(path[0], s);
        assert_eq!(*path.last().unwrap(), g);
        for w in path.windows(2) {
            let c = segment_clearance(w[0], w[1], &wall);
            assert!(c >= 0.02 - 1e-9, "{c} on {w:?}");
        }
        // Close to the shortest way round: over the top or bottom of the wall.
        let len: f64 = path
            .windows(2)
            .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
            .sum();
        assert!(len < 1.6, "{len}");
    }

    #[test]
    fn a_module_parked_between_two_others_can_leave_sideways() {
        // Neighbours touching on both sides: leaving perpendicular, the clearance grows only
        // quadratically at first, which the taper allows.
        let sides = [
            Disk {
                centre: [-0.1, 0.0],
                radius: 0.1,
            },
            Disk {
                centre: [0.1, 0.0],
                radius: 0.1,
            },
            Disk {
                centre: [0.0, -0.1],
                radius: 0.1,
            },
        ];
        let path = plan_path([0.0, 0.0], [0.0, 0.5], &sides, 0.02).unwrap();
        assert_eq!(path.len(), 2, "{path:?}");
    }

    #[test]
    fn an_enclosed_goal_is_unreachable() {
        let ring: Vec<Disk> = (0..12)
            .map(|k| {
                let a = k as f64 * std::f64::consts::TAU / 12.0;
                Disk {
                    centre: [0.3 * a.cos(), 0.3 * a.sin()],
                    radius: 0.1,
                }
            })
            .collect();
        assert!(plan_path([1.0, 0.0], [0.0, 0.0], &ring, 0.02).is_none());
    }

    #[test]
    fn the_reference_turns_on_the_spot_then_drives_and_stops() {
        let plan = ApproachPlan::new(0.0, &[[0.0, 0.0], [0.0, 0.3]], [0.0, 0.36]);
        let r0 = plan.at(0.0);
        assert!(r0.v == 0.0 && (r0.omega - TURN_RATE).abs() < 1e-15);
        let turned = std::f64::consts::FRAC_PI_2 / TURN_RATE;
        let r = plan.at(turned + 0.5);
        assert!((r.theta - std::f64::consts::FRAC_PI_2).abs() < 1e-12 && r.v > 0.0 && r.x == 0.0);
        let end = plan.at(plan.duration() + 1.0);
        assert!(end.v == 0.0 && (end.y - 0.36).abs() < 1e-12, "{end:?}");
        assert!((plan.length - 0.36).abs() < 1e-12);
        // The speed never exceeds the cruise speed, and the docking leg is slow.
        let mut t = 0.0;
        while t < plan.duration() {
            let r = plan.at(t);
            assert!(r.v <= CRUISE_SPEED + 1e-12);
            if t > plan.final_leg_start {
                assert!(r.v <= DOCK_SPEED + 1e-12);
            }
            t += 0.01;
        }
    }
}
