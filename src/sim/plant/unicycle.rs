//! The lone module's plant: a unicycle driven by its wheel speed and steering rate.

use crate::math;
use crate::sim::engine::Plant;

/// Advances a unicycle pose (x, y, θ) by speed `v` (m/s) and turn rate `w` (rad/s) held for `dt`
/// (s), exactly (an arc; a straight segment when w·dt is negligible).
pub fn integrate_unicycle(pose: [f64; 3], v: f64, w: f64, dt: f64) -> [f64; 3] {
    let th1 = pose[2] + w * dt;
    if (w * dt).abs() < 1e-9 {
        let mid = pose[2] + 0.5 * w * dt;
        [
            pose[0] + v * dt * math::cos(mid),
            pose[1] + v * dt * math::sin(mid),
            th1,
        ]
    } else {
        let r = v / w;
        [
            pose[0] + r * (math::sin(th1) - math::sin(pose[2])),
            pose[1] - r * (math::cos(th1) - math::cos(pose[2])),
            th1,
        ]
    }
}

/// A lone module as a unicycle: channel 0 is the wheel's linear speed v (m/s), channel 1 the
/// steering rate θ̇ (rad/s) of its heading; each period is integrated exactly.
#[derive(Debug, Clone, PartialEq)]
pub struct UnicyclePlant {
    /// Pose (x m, y m, θ rad; θ not wrapped, so it is continuous).
    pub pose: [f64; 3],
}

impl Plant for UnicyclePlant {
    type Step = ();

    fn pose(&self) -> [f64; 3] {
        self.pose
    }

    fn blank_step(&self) {}

    fn step(&mut self, applied: Option<&[f64]>, dt: f64, _: &mut ()) {
        let (v, w) = applied.map_or((0.0, 0.0), |u| (u[0], u[1]));
        self.pose = integrate_unicycle(self.pose, v, w, dt);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_integration_closes_a_circle() {
        let (v, w) = (0.04, 0.16);
        let mut p = [0.0; 3];
        let steps = 3927; // ≈ one lap of 2π/0.16 s at 0.01 s
        let h = std::f64::consts::TAU / w / steps as f64;
        for _ in 0..steps {
            p = integrate_unicycle(p, v, w, h);
        }
        assert!(p[0].abs() < 1e-12 && p[1].abs() < 1e-12, "{p:?}");
    }

    #[test]
    fn no_command_holds_the_module_still() {
        let mut m = UnicyclePlant {
            pose: [0.1, 0.2, 0.3],
        };
        m.step(None, 0.01, &mut ());
        assert_eq!(m.pose, [0.1, 0.2, 0.3]);
        m.step(Some(&[0.05, 0.0][..]), 2.0, &mut ());
        assert!((m.pose[0] - (0.1 + 0.1 * 0.3f64.cos())).abs() < 1e-15);
    }
}
