//! The state every aggregation stage reads and advances: the run's inputs, every module's pose,
//! the clock, the clearance tracker, the recorded frames and the stage spans.
//!
//! A stage moves modules by writing [`World::poses`] and [`World::t`], then calls
//! [`World::record`], which measures every clearance at that instant and appends a frame; that is
//! the only place frames are made, so every recorded instant is also a measured one.

use super::timeline::{Frame, Phase, Timeline};
use super::{
    AggregateSettings, ClearanceAt, Object, Stage, StageSpan, StartPose, OVERLAP_TOLERANCE,
};
use crate::formation::Formation;
use crate::math;
use crate::trajectory::Trajectory;

/// The smallest clearances seen so far, between module pairs and between modules and the object
/// (modules are disks of the docked centre distance d).
#[derive(Debug, Clone, PartialEq)]
pub struct ClearanceTracker {
    /// Docked centre distance d, m.
    pub diameter: f64,
    /// `docked[i][j]`: modules i and j are docked to each other (their contact is by design).
    pub docked: Vec<Vec<bool>>,
    /// `in_place[i]`: module i is docked in its slot (its contact with the caged object is by design).
    pub in_place: Vec<bool>,
    /// Smallest clearance over every pair so far, m.
    pub min_all: f64,
    /// Smallest clearance over the pairs not in contact by design, m, with when and between whom.
    pub min_undocked: ClearanceAt,
    /// Penetration of an in-place module into the object counted as contact (clearance 0), m:
    /// 0 except in the dynamic transport, whose rigid-body contacts rest slightly interpenetrated.
    pub contact_tolerance: f64,
    /// Deepest such contact penetration seen, m (0 when none).
    pub deepest_contact: f64,
}

impl ClearanceTracker {
    /// A tracker for `n` modules of diameter `diameter` (m), nothing measured yet.
    pub fn new(n: usize, diameter: f64) -> ClearanceTracker {
        ClearanceTracker {
            diameter,
            docked: vec![vec![false; n]; n],
            in_place: vec![false; n],
            min_all: f64::INFINITY,
            min_undocked: ClearanceAt {
                clearance: f64::INFINITY,
                t: 0.0,
                between: [String::new(), String::new()],
            },
            contact_tolerance: 0.0,
            deepest_contact: 0.0,
        }
    }

    /// Measures one configuration at time `t` (s): `poses` of the modules named `ids`, the object
    /// `object` at `object_pose` (x m, y m, ψ rad).
    pub fn measure(
        &mut self,
        t: f64,
        poses: &[[f64; 3]],
        ids: &[String],
        object: &Object,
        object_pose: [f64; 3],
    ) {
        let n = poses.len();
        for i in 0..n {
            for j in i + 1..n {
                let c = math::hypot(poses[i][0] - poses[j][0], poses[i][1] - poses[j][1])
                    - self.diameter;
                self.min_all = self.min_all.min(c);
                if !self.docked[i][j] && c < self.min_undocked.clearance {
                    self.min_undocked = ClearanceAt {
                        clearance: c,
                        t,
                        between: [ids[i].clone(), ids[j].clone()],
                    };
                }
            }
            let mut c = object.signed_distance([poses[i][0], poses[i][1]], object_pose)
                - 0.5 * self.diameter;
            if self.in_place[i] && c < 0.0 && c >= -self.contact_tolerance {
                self.deepest_contact = self.deepest_contact.max(-c);
                c = 0.0;
            }
            self.min_all = self.min_all.min(c);
            if !self.in_place[i] && c < self.min_undocked.clearance {
                self.min_undocked = ClearanceAt {
                    clearance: c,
                    t,
                    between: [ids[i].clone(), "object".into()],
                };
            }
        }
    }

    /// Whether no overlap deeper than [`OVERLAP_TOLERANCE`] has been seen.
    pub fn overlap_free(&self) -> bool {
        self.min_all >= -OVERLAP_TOLERANCE
    }
}

/// The shared state of one aggregation run.
#[derive(Debug, Clone)]
pub struct World<'a> {
    /// The target formation.
    pub formation: &'a Formation,
    /// The object to cage and carry.
    pub object: &'a Object,
    /// The transport trajectory (its start places the structure).
    pub trajectory: &'a Trajectory,
    /// The settings of the run.
    pub settings: &'a AggregateSettings,
    /// The lone modules' start poses.
    pub starts: &'a [StartPose],
    /// Module ids (start order).
    pub ids: Vec<String>,
    /// Every module's pose now (x m, y m, wheel heading rad, world frame).
    pub poses: Vec<[f64; 3]>,
    /// The object's pose now (x m, y m, ψ rad).
    pub object_pose: [f64; 3],
    /// Simulated time now, s.
    pub t: f64,
    /// Control steps simulated so far.
    pub steps: usize,
    /// The clearances seen so far.
    pub clearance: ClearanceTracker,
    /// Every recorded instant.
    pub frames: Vec<Frame>,
    /// When each module docked, s.
    pub docked_at: Vec<Option<f64>>,
    /// The spans of the stages run so far, in order.
    pub spans: Vec<StageSpan>,
}

impl<'a> World<'a> {
    /// The world at t = 0: every module at its start, the object at the trajectory's initial
    /// pose, nothing recorded.
    pub fn new(
        formation: &'a Formation,
        object: &'a Object,
        starts: &'a [StartPose],
        trajectory: &'a Trajectory,
        settings: &'a AggregateSettings,
    ) -> World<'a> {
        let n = starts.len();
        World {
            formation,
            object,
            trajectory,
            settings,
            starts,
            ids: starts.iter().map(|s| s.id.clone()).collect(),
            poses: starts.iter().map(|s| s.pose).collect(),
            object_pose: super::object_start(trajectory),
            t: 0.0,
            steps: 0,
            clearance: ClearanceTracker::new(n, formation.module_diameter),
            frames: Vec::new(),
            docked_at: vec![None; n],
            spans: Vec::new(),
        }
    }

    /// Docked centre distance d, m.
    pub fn diameter(&self) -> f64 {
        self.formation.module_diameter
    }

    /// Command delay of every controller in whole control periods.
    pub fn delay_steps(&self) -> usize {
        (self.settings.delay / self.settings.dt).round() as usize
    }

    /// Measures the clearances of the current configuration at the current time.
    pub fn measure(&mut self) {
        self.clearance.measure(
            self.t,
            &self.poses,
            &self.ids,
            self.object,
            self.object_pose,
        );
    }

    /// Measures the current configuration, then appends it as a frame of `phase` in which
    /// `moving` (a module index) is the module that moves.
    pub fn record(&mut self, phase: Phase, moving: Option<usize>) {
        self.measure();
        self.frames.push(Frame {
            t: self.t,
            phase,
            moving,
            poses: self.poses.clone(),
            object: self.object_pose,
        });
    }

    /// Module `m` docks now: the magnets pull it onto `slot` (m, world; the last frame shows it
    /// there), it counts as in place and as docked to the modules `partners`, and the clearances
    /// are measured again.
    pub fn dock(&mut self, m: usize, slot: [f64; 2], partners: &[usize]) {
        self.poses[m][0] = slot[0];
        self.poses[m][1] = slot[1];
        if let Some(f) = self.frames.last_mut() {
            f.poses[m] = self.poses[m];
        }
        self.docked_at[m] = Some(self.t);
        self.clearance.in_place[m] = true;
        for &j in partners {
            self.clearance.docked[m][j] = true;
            self.clearance.docked[j][m] = true;
        }
        self.measure();
    }

    /// Closes the span of `stage` at `end` (s); it starts where the previous stage ended (0 for
    /// the first).
    pub fn close_stage(&mut self, stage: Stage, end: f64) {
        let start = self.spans.last().map_or(0.0, |s| s.end);
        self.spans.push(StageSpan {
            name: stage,
            start,
            end,
        });
    }

    /// The timeline of the run, given the slot id each module fills (None: it stays put).
    pub fn into_timeline(self, slots: Vec<Option<String>>) -> Timeline {
        Timeline {
            ids: self.ids,
            slots,
            docked_at: self.docked_at,
            diameter: self.formation.module_diameter,
            object: self.object.clone(),
            frames: self.frames,
        }
    }
}
