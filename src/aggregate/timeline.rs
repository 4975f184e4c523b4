//! The per-step record of an aggregation run: every module's pose at every control step, tagged
//! with what was happening ([`Phase`]: a stage, with the approach split into free-space driving and
//! the final docking leg), and its JSON form (`timeline.json`).

use serde::Serialize;

use super::{Object, Stage};

/// What happens at one instant: the stage, with the approach split into its two legs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// A module drives through free space towards its slot.
    Approach,
    /// A module's final approach along the docking face normal.
    Dock,
    /// The wheels turn to the optimized headings.
    Reorient,
    /// The structure carries the object along the trajectory.
    Transport,
}

impl Phase {
    /// Lower-case name used in the timeline and the plots.
    pub fn name(self) -> &'static str {
        match self {
            Phase::Approach => "approach",
            Phase::Dock => "dock",
            Phase::Reorient => "reorient",
            Phase::Transport => "transport",
        }
    }

    /// The stage this phase belongs to (docking is the end of the approach).
    pub fn stage(self) -> Stage {
        match self {
            Phase::Approach | Phase::Dock => Stage::Approach,
            Phase::Reorient => Stage::Reorient,
            Phase::Transport => Stage::Transport,
        }
    }
}

/// Every module's pose at one instant.
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Time, s.
    pub t: f64,
    /// What happens at this instant.
    pub phase: Phase,
    /// The module that moves (approach and dock phases), index into [`Timeline::ids`].
    pub moving: Option<usize>,
    /// Pose of every module (x m, y m, wheel heading rad, world frame).
    pub poses: Vec<[f64; 3]>,
    /// The object's pose (x m, y m, ψ rad).
    pub object: [f64; 3],
}

/// The whole run, one frame per control step (and one at t = 0).
#[derive(Debug, Clone)]
pub struct Timeline {
    /// Module ids (start order).
    pub ids: Vec<String>,
    /// Slot (formation module id) each module fills, if any.
    pub slots: Vec<Option<String>>,
    /// When each module docked, s (None: it never moves).
    pub docked_at: Vec<Option<f64>>,
    /// Docked centre distance d, m.
    pub diameter: f64,
    /// The object.
    pub object: Object,
    /// The frames.
    pub frames: Vec<Frame>,
}

impl Timeline {
    /// Indices of frames about `every` s apart, the first and the last included.
    pub fn sampled_indices(&self, every: f64) -> Vec<usize> {
        let mut out = Vec::new();
        let mut next = f64::NEG_INFINITY;
        for (k, f) in self.frames.iter().enumerate() {
            if f.t >= next - 1e-9 {
                out.push(k);
                next = f.t + every;
            }
        }
        let last = self.frames.len().saturating_sub(1);
        if out.last().is_some_and(|&k| k != last) {
            out.push(last);
        }
        out
    }

    /// Frames about `every` s apart (and the last one), for output.
    pub fn sampled(&self, every: f64) -> Vec<&Frame> {
        self.sampled_indices(every)
            .into_iter()
            .map(|k| &self.frames[k])
            .collect()
    }

    /// The timeline as JSON with frames about `every` s apart: ids, slots, diameter, object spec
    /// and `frames: [{t, stage, moving, poses: [[x, y, theta], ...], object: [x, y, psi]}]`.
    pub fn to_json(&self, every: f64) -> String {
        let frames: Vec<serde_json::Value> = self
            .sampled(every)
            .into_iter()
            .map(|f| {
                serde_json::json!({
                    "t": f.t,
                    "stage": f.phase,
                    "moving": f.moving.map(|m| self.ids[m].clone()),
                    "poses": f.poses,
                    "object": f.object,
                })
            })
            .collect();
        let v = serde_json::json!({
            "units": {"t": "s", "x": "m", "y": "m", "theta": "rad", "psi": "rad"},
            "ids": self.ids,
            "slots": self.slots,
            "module_diameter": self.diameter,
            "object": self.object.spec(),
            "frame_interval": every,
            "frames": frames,
        });
        let mut s = serde_json::to_string_pretty(&v).unwrap_or_default();
        s.push('\n');
        s
    }
}
