//! The exported omni-wheel: a hub on the drive axle and passive spherical rollers on its rim.
//!
//! Frame of a wheel: x along the drive direction e_i, y along the axle a_i, z up; origin on the
//! axle at height R. K spheres of radius r sit on a circle of radius c in the wheel's mid-plane
//! (x–z), evenly spaced at β_k = 2πk/K, so that the contact stays in the mid-plane where M puts
//! it. Each roller turns freely about the rim's tangent (cos β_k, 0, sin β_k): at the bottom that
//! is the drive direction, so the wheel rolls across e_i (against only the rollers' rolling
//! resistance) and drives along it. Two designs ([`WheelDesign`]):
//!
//! - [`WheelDesign::Rim`] (MJCF): K = 24 small rollers, r = 0.19 R — two staggered rows of 12
//!   folded into the mid-plane, the look of a real double-row omni-wheel.
//! - [`WheelDesign::Ball`] (URDF): K = 8 large overlapping rollers, r = 0.85 R, each a ball on a
//!   short eccentric (c ≈ 0.15 R). PyBullet handles at most 128 degrees of freedom per body (the
//!   free base's 6 plus one per joint), so a wheel there can afford few rollers: 9 joints per
//!   module fit 13 modules. Large overlapping balls keep the ride nearly as smooth as 24 small
//!   rollers with a third of the joints.
//!
//! With the nearest roller Δ away from the bottom, the axle stands h(φ) = c cos Δ + r above the
//! floor and the wheel advances h·ω; over a revolution Δ sweeps [−π/K, π/K] evenly, so the mean
//! of h is c·sin(a)/a + r with a = π/K. The orbit c = (R − r)·a/sin(a) makes that mean exactly R:
//! a revolution rolls 2πR, as the kinematic model assumes; h ripples by c(1 − cos a) around it
//! (0.19 mm for the rim design, 0.33 mm for the ball design, at R = 28 mm; 0.38 mm for the ball
//! design built 0.62 mm taller for URDF's contact sink). Where the consumer's
//! floor contact is compliant enough to sink the wheel by a `sink` s under its load (URDF, see
//! `urdf.rs`), the orbit is c = (R + s − r)·a/sin(a): the mean unloaded height is R + s and the
//! loaded one R.
//!
//! Masses: the wheel (hub and rollers) weighs m_w = 2J/R², a disk of radius R with the settings'
//! axle inertia J; 30 % of it is in the rollers, and the hub's axle inertia is J less the
//! rollers' share, so the whole wheel has exactly J about its axle.

use crate::math;
use std::f64::consts::PI;

/// One passive roller in the wheel frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Roller {
    /// Centre, m (wheel frame).
    pub center: [f64; 3],
    /// Unit rotation axis (the rim's tangent).
    pub axis: [f64; 3],
}

/// The omni-wheel of every module.
#[derive(Debug, Clone, PartialEq)]
pub struct WheelModel {
    /// Rolling radius R, m (the mean axle height over a revolution).
    pub radius: f64,
    /// Radius of each spherical roller, m.
    pub roller_radius: f64,
    /// Distance of the roller centres from the axle, m.
    pub roller_orbit: f64,
    /// Mass of each roller, kg.
    pub roller_mass: f64,
    /// Mass of the hub, kg.
    pub hub_mass: f64,
    /// Hub inertia about the axle, kg·m².
    pub hub_axial_inertia: f64,
    /// Hub inertia about a diameter, kg·m².
    pub hub_radial_inertia: f64,
    /// The rollers, in order of their angle β_k from the bottom.
    pub rollers: Vec<Roller>,
}

/// How the rollers of a wheel are laid out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WheelDesign {
    /// 24 small rollers on the rim (r = 0.19 R).
    Rim,
    /// 8 large overlapping rollers (r = 0.85 R), for consumers with few joints to spare.
    Ball,
}

impl WheelDesign {
    /// Number of rollers K.
    pub fn rollers(self) -> usize {
        match self {
            WheelDesign::Rim => 24,
            WheelDesign::Ball => 8,
        }
    }

    /// Roller radius as a share of the wheel radius.
    pub fn radius_share(self) -> f64 {
        match self {
            WheelDesign::Rim => 0.19,
            WheelDesign::Ball => 0.85,
        }
    }
}

impl WheelModel {
    /// Most rollers a wheel has (of any design).
    pub const ROLLERS: usize = 24;
    /// Share of the wheel's mass carried by its rollers.
    pub const ROLLER_MASS_SHARE: f64 = 0.3;

    /// The wheel of `design` with rolling radius `radius` (m) under load, axle inertia `inertia`
    /// (kg·m²), on a module of mass `module_mass` (kg), whose floor contact sinks by `sink` (m)
    /// under the wheel's load; `Err` says why when the wheel would not fit in the module's mass.
    pub fn new(
        design: WheelDesign,
        radius: f64,
        inertia: f64,
        module_mass: f64,
        sink: f64,
    ) -> Result<WheelModel, String> {
        if inertia <= 0.0 {
            return Err("wheel_inertia must be > 0 to export a wheel with mass".into());
        }
        let mass = 2.0 * inertia / (radius * radius);
        if mass > 0.5 * module_mass {
            return Err(format!(
                "wheel_inertia {inertia} kg·m² makes a {mass:.4} kg wheel (a disk of radius {radius} m), more than half of module_mass {module_mass} kg"
            ));
        }
        let count = design.rollers();
        let r = design.radius_share() * radius;
        let a = PI / count as f64;
        let c = (radius + sink - r) * a / math::sin(a);
        let roller_mass = Self::ROLLER_MASS_SHARE * mass / count as f64;
        let roller_axial = count as f64 * roller_mass * (c * c + 0.4 * r * r);
        let hub_axial = inertia - roller_axial;
        let rollers = (0..count)
            .map(|k| {
                let beta = 2.0 * PI * k as f64 / count as f64;
                let (s, co) = math::sin_cos(beta);
                Roller {
                    center: [c * s, 0.0, -c * co],
                    axis: [co, 0.0, s],
                }
            })
            .collect();
        Ok(WheelModel {
            radius,
            roller_radius: r,
            roller_orbit: c,
            roller_mass,
            hub_mass: mass - count as f64 * roller_mass,
            hub_axial_inertia: hub_axial,
            hub_radial_inertia: 0.5 * hub_axial,
            rollers,
        })
    }

    /// Mass of the whole wheel (hub and rollers), kg.
    pub fn mass(&self) -> f64 {
        self.hub_mass + self.rollers.len() as f64 * self.roller_mass
    }

    /// Moment of inertia of one roller about any axis through its centre (a solid sphere), kg·m².
    pub fn roller_inertia(&self) -> f64 {
        0.4 * self.roller_mass * self.roller_radius * self.roller_radius
    }

    /// Inertia of the whole wheel about its axle, kg·m² (hub plus rollers by parallel axes).
    pub fn axial_inertia(&self) -> f64 {
        let c2 = self.roller_orbit * self.roller_orbit;
        self.hub_axial_inertia
            + self.rollers.len() as f64 * (self.roller_mass * c2 + self.roller_inertia())
    }

    /// Axle height above the floor, m, when the wheel has turned by `phi` rad from a roller at the
    /// bottom: c·cos Δ + r for the roller nearest the bottom.
    pub fn axle_height(&self, phi: f64) -> f64 {
        self.rollers
            .iter()
            .map(|ro| {
                // Rotating the wheel by φ about its axle (y) moves the roller's angle by φ.
                let beta = math::atan2(ro.center[0], -ro.center[2]) + phi;
                self.roller_orbit * math::cos(beta)
            })
            .fold(f64::NEG_INFINITY, f64::max)
            + self.roller_radius
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DESIGNS: [WheelDesign; 2] = [WheelDesign::Rim, WheelDesign::Ball];

    fn wheel(design: WheelDesign) -> WheelModel {
        WheelModel::new(design, 0.028, 8.0e-6, 0.253, 0.0).unwrap()
    }

    #[test]
    fn the_mean_axle_height_over_a_revolution_is_the_wheel_radius_plus_the_sink() {
        for ((design, ripple), sink) in DESIGNS.into_iter().zip([2.0e-4, 4.0e-4]).zip([0.0, 6e-4]) {
            let w = WheelModel::new(design, 0.028, 8.0e-6, 0.253, sink).unwrap();
            assert!((w.axial_inertia() - 8.0e-6).abs() < 1e-18);
            let k = 100_000;
            let mean = (0..k)
                .map(|i| w.axle_height(2.0 * PI * (i as f64 + 0.5) / k as f64))
                .sum::<f64>()
                / k as f64;
            // Unloaded; the load sinks the wheel by `sink` and leaves R.
            assert!(
                (mean - 0.028 - sink).abs() < 1e-9,
                "mean rolling radius {mean}"
            );
            let half_pitch = PI / design.rollers() as f64;
            let (lo, hi) = (w.axle_height(half_pitch), w.axle_height(0.0));
            assert!(hi > lo && hi - lo < ripple, "ripple {} m", hi - lo);
        }
    }

    #[test]
    fn the_whole_wheel_has_the_settings_axle_inertia_and_disk_mass() {
        for design in DESIGNS {
            let w = wheel(design);
            assert!((w.axial_inertia() - 8.0e-6).abs() < 1e-18);
            assert!((w.mass() - 2.0 * 8.0e-6 / (0.028 * 0.028)).abs() < 1e-15);
            assert!(w.hub_axial_inertia > 0.0 && w.hub_mass > 0.0 && w.roller_mass > 0.0);
        }
    }

    #[test]
    fn rollers_ride_the_rim_and_turn_about_its_tangent() {
        for design in DESIGNS {
            let w = wheel(design);
            assert_eq!(w.rollers.len(), design.rollers());
            assert!(w.rollers.len() <= WheelModel::ROLLERS);
            let bottom = w.rollers[0];
            assert!((bottom.center[2] + w.roller_orbit).abs() < 1e-15);
            assert_eq!(bottom.axis, [1.0, 0.0, 0.0]);
        }
        let w = wheel(WheelDesign::Rim);
        let bottom = w.rollers[0];
        assert!((bottom.center[2] + w.roller_orbit).abs() < 1e-15);
        assert_eq!(
            bottom.axis,
            [1.0, 0.0, 0.0],
            "the bottom roller turns about e_i"
        );
        for ro in &w.rollers {
            let radial = ro.center.map(|v| v / w.roller_orbit);
            let dot: f64 = radial.iter().zip(&ro.axis).map(|(a, b)| a * b).sum();
            assert!(dot.abs() < 1e-12, "axis not tangent");
            assert_eq!(ro.center[1], 0.0);
        }
        // Neighbours in one row (every other roller) do not overlap.
        let (a, b) = (w.rollers[0].center, w.rollers[2].center);
        let d = ((a[0] - b[0]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
        assert!(d > 2.0 * w.roller_radius, "{d}");
    }

    #[test]
    fn a_wheel_heavier_than_half_the_module_or_without_inertia_is_refused() {
        let e = WheelModel::new(WheelDesign::Rim, 0.028, 1.0e-3, 0.253, 0.0).unwrap_err();
        assert!(e.contains("more than half of module_mass"), "{e}");
        let e = WheelModel::new(WheelDesign::Ball, 0.028, 0.0, 0.253, 0.0).unwrap_err();
        assert!(e.contains("wheel_inertia must be > 0"), "{e}");
    }
}
