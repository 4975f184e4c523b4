//! The signal path between a controller and a plant: the seeded measurement noise, the input
//! saturation and the command delay line. Each is written once and used by every run.

use crate::math;

/// Standard normal deviates by the Box–Muller transform from a seeded RNG (deterministic).
#[derive(Debug, Clone)]
pub struct Gaussian {
    rng: rand::rngs::StdRng,
    spare: Option<f64>,
}

impl Gaussian {
    /// A generator seeded with `seed`.
    pub fn new(seed: u64) -> Gaussian {
        use rand::SeedableRng;
        Gaussian {
            rng: rand::rngs::StdRng::seed_from_u64(seed),
            spare: None,
        }
    }

    /// The next N(0, 1) deviate (dimensionless); deviates come in pairs, the second one is kept.
    pub fn draw(&mut self) -> f64 {
        use rand::Rng;
        if let Some(s) = self.spare.take() {
            return s;
        }
        // u1 in (0, 1] so the logarithm is finite.
        let u1: f64 = 1.0 - self.rng.random::<f64>();
        let u2: f64 = self.rng.random::<f64>();
        let r = (-2.0 * math::ln(u1)).sqrt();
        let (s, c) = math::sin_cos(std::f64::consts::TAU * u2);
        self.spare = Some(r * s);
        r * c
    }
}

/// Settings of the pose-measurement noise: standard deviations and seed.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct NoiseSettings {
    /// Standard deviation of the measured x and y, m (≥ 0).
    pub position: f64,
    /// Standard deviation of the measured heading, rad (≥ 0).
    pub heading: f64,
    /// Seed of the deviates.
    pub seed: u64,
}

/// What the controller measures: the true pose plus seeded Gaussian noise.
#[derive(Debug, Clone)]
pub struct PoseNoise {
    settings: NoiseSettings,
    gaussian: Gaussian,
}

impl PoseNoise {
    /// The noise source of `settings` (no deviates are drawn when both deviations are 0).
    pub fn new(settings: NoiseSettings) -> PoseNoise {
        PoseNoise {
            settings,
            gaussian: Gaussian::new(settings.seed),
        }
    }

    /// The measured pose (m, m, rad) of the true `pose`: three deviates per call, x, y then heading.
    #[inline]
    pub fn measure(&mut self, pose: [f64; 3]) -> [f64; 3] {
        let s = self.settings;
        let mut measured = pose;
        if s.position > 0.0 || s.heading > 0.0 {
            measured[0] += s.position * self.gaussian.draw();
            measured[1] += s.position * self.gaussian.draw();
            measured[2] += s.heading * self.gaussian.draw();
        }
        measured
    }
}

/// How the actuators limit a command before it is sent.
#[derive(Debug, Clone, PartialEq)]
pub enum Saturation {
    /// No limit.
    Off,
    /// Scale every channel by one factor so that max_i |u_i| ≤ the limit (keeps the command's
    /// direction: a structure's wheel speeds, rad/s).
    ScaleAll(f64),
    /// Clip channel i to |u_i| ≤ limit i on its own (a lone module's speed m/s and steering rate
    /// rad/s).
    Clip(Vec<f64>),
}

impl Saturation {
    /// Limits `u` in place; returns whether any channel changed.
    #[inline]
    pub fn apply(&self, u: &mut [f64]) -> bool {
        match self {
            Saturation::Off => false,
            Saturation::ScaleAll(max) => {
                let peak = u.iter().fold(0.0f64, |m, w| m.max(w.abs()));
                if peak > *max {
                    let scale = max / peak;
                    u.iter_mut().for_each(|w| *w *= scale);
                    true
                } else {
                    false
                }
            }
            Saturation::Clip(limits) => {
                let mut changed = false;
                for (x, &m) in u.iter_mut().zip(limits) {
                    let c = x.clamp(-m, m);
                    changed |= c != *x;
                    *x = c;
                }
                changed
            }
        }
    }
}

/// A command leaving the delay line: the values (one per channel) and whether the saturation
/// limited them when they were computed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Applied<'a> {
    /// The command, one value per channel (rad/s per wheel, or m/s and rad/s for a lone module).
    pub values: &'a [f64],
    /// Whether the saturation changed it.
    pub saturated: bool,
}

/// The command delay: what is pushed at step k comes out at step k + d.
///
/// A ring of d + 1 slots: each push writes the slot after the previous one (wrapping) and releases
/// the oldest command, d pushes back, which sits in the slot after the one just written (the slot
/// just written when d = 0). During the first d steps nothing has arrived yet: [`DelayLine::push`]
/// returns `None`, which the plants take as all-zero setpoints. The ring position is a counter
/// that wraps by comparison, so a step does no integer division.
#[derive(Debug, Clone)]
pub struct DelayLine {
    width: usize,
    delay: usize,
    slots: Vec<f64>,
    flags: Vec<bool>,
    /// Commands pushed since the start or the last clear (counting stops at d).
    pushed: usize,
    /// The slot the next push writes, 0..=d.
    next: usize,
}

impl DelayLine {
    /// A delay of `delay_steps` control steps for commands of `width` channels.
    pub fn new(width: usize, delay_steps: usize) -> DelayLine {
        DelayLine {
            width,
            delay: delay_steps,
            slots: vec![0.0; (delay_steps + 1) * width],
            flags: vec![false; delay_steps + 1],
            pushed: 0,
            next: 0,
        }
    }

    /// The delay d, control steps.
    pub fn delay_steps(&self) -> usize {
        self.delay
    }

    /// Queues this step's `command` (with its saturation flag) and returns the command pushed d
    /// steps ago, or `None` while fewer than d + 1 commands have been pushed.
    #[inline]
    pub fn push(&mut self, command: &[f64], saturated: bool) -> Option<Applied<'_>> {
        let (n, d, slot) = (self.width, self.delay, self.next);
        let after = if slot == d { 0 } else { slot + 1 };
        self.slots[slot * n..(slot + 1) * n].copy_from_slice(command);
        self.flags[slot] = saturated;
        self.next = after;
        let arrived = self.pushed >= d;
        if !arrived {
            self.pushed += 1;
        }
        arrived.then(|| Applied {
            values: &self.slots[after * n..(after + 1) * n],
            saturated: self.flags[after],
        })
    }

    /// Forgets every queued command: the next d pushes return `None` again.
    pub fn clear(&mut self) {
        self.pushed = 0;
        self.next = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaussian_has_unit_moments_and_is_seeded() {
        let mut g = Gaussian::new(7);
        let xs: Vec<f64> = (0..200_000).map(|_| g.draw()).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(
            mean.abs() < 0.01 && (var - 1.0).abs() < 0.01,
            "{mean} {var}"
        );
        let mut h = Gaussian::new(7);
        assert!(xs[..10].iter().all(|&x| x.to_bits() == h.draw().to_bits()));
        let mut other = Gaussian::new(8);
        assert_ne!(xs[0].to_bits(), other.draw().to_bits());
    }

    #[test]
    fn pose_noise_is_seeded_drawn_in_order_and_silent_when_off() {
        let settings = NoiseSettings {
            position: 0.01,
            heading: 0.1,
            seed: 3,
        };
        let (mut a, mut b) = (PoseNoise::new(settings), PoseNoise::new(settings));
        let mut g = Gaussian::new(3);
        for _ in 0..5 {
            let m = a.measure([1.0, 2.0, 3.0]);
            assert_eq!(
                m.map(f64::to_bits),
                b.measure([1.0, 2.0, 3.0]).map(f64::to_bits)
            );
            let want = [
                1.0 + 0.01 * g.draw(),
                2.0 + 0.01 * g.draw(),
                3.0 + 0.1 * g.draw(),
            ];
            assert_eq!(m, want);
        }
        let mut off = PoseNoise::new(NoiseSettings::default());
        assert_eq!(off.measure([1.0, 2.0, 3.0]), [1.0, 2.0, 3.0]);
    }

    #[test]
    fn delay_line_releases_step_k_at_step_k_plus_d_and_nothing_before() {
        for d in 0..4 {
            let mut line = DelayLine::new(2, d);
            for k in 0..10 {
                let cmd = [k as f64, -(k as f64)];
                let out = line.push(&cmd, k % 3 == 0);
                if k < d {
                    assert!(out.is_none(), "d = {d}, k = {k}");
                } else {
                    let a = out.unwrap();
                    let src = (k - d) as f64;
                    assert_eq!(a.values, &[src, -src], "d = {d}, k = {k}");
                    assert_eq!(a.saturated, (k - d) % 3 == 0);
                }
            }
            line.clear();
            for k in 0..d {
                assert!(
                    line.push(&[1.0, 1.0], false).is_none(),
                    "after clear, k = {k}"
                );
            }
            assert!(line.push(&[2.0, 2.0], false).is_some());
        }
    }

    #[test]
    fn saturation_scales_all_or_clips_each() {
        let mut u = [3.0, -6.0, 1.5];
        assert!(Saturation::ScaleAll(2.0).apply(&mut u));
        assert_eq!(u, [1.0, -2.0, 0.5]);
        assert!(!Saturation::ScaleAll(2.0).apply(&mut u));
        let mut v = [0.1, -3.0];
        assert!(Saturation::Clip(vec![0.073, 1.5]).apply(&mut v));
        assert_eq!(v, [0.073, -1.5]);
        let mut w = [0.05, 1.0];
        assert!(!Saturation::Clip(vec![0.073, 1.5]).apply(&mut w));
        assert!(!Saturation::Off.apply(&mut [1e9]));
    }
}
