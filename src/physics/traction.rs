//! The implicit wheel–ground solve of one physics step: traction with a Coulomb limit by an
//! active set, rolling resistance across the wheel, coupled to the body twist and wheel speeds.
//!
//! Unknowns at the end of the step h: the body twist V⁺ = (v_x, v_y, ω) of the centre of mass
//! in a world-aligned frame frozen at the step start, and per wheel the traction F_i along its
//! drive direction e_i, the lateral force L_i along n_i = e_i rotated by +90°, the wheel speed ω_i⁺.
//! With j_i = (e_i, a_i × e_i) and k_i = (n_i, a_i × n_i) (a_i the wheel's arm from the centre of
//! mass), e_i·u_i = j_i·V and n_i·u_i = k_i·V. The equations are
//!
//! ```text
//! M (V⁺ − V) / h = Σ_i j_i F_i + Σ_i k_i L_i                    (M = diag(m, m, I))
//! ω_i⁺ = a_i − β_i F_i                                          (the motor step, see motor.rs)
//! F_i = C_i s_i,  s_i = R ω_i⁺ − j_i·V⁺,   |F_i| ≤ μ N_i        (C_i = k N_i, k the tyre's)
//! L_i = −c_i k_i·V⁺,  c_i = c_r N_i / √((k_i·V)² + w₀²)          (secant, frozen at the step start)
//! ```
//!
//! A wheel in the linear (sticking) set has F_i = κ_i (R a_i − j_i·V⁺), κ_i = C_i / (1 + C_i R β_i);
//! a wheel in the sliding set has F_i = σ_i μ N_i. Either way the body equation is a 3×3
//! symmetric positive-definite system in V⁺, solved in closed form. The active set starts
//! from the previous step's and is updated until consistent: a sticking wheel whose force
//! exceeds μN_i slides; a sliding wheel whose slip would not carry μN_i in its direction sticks.
//! Everything the body sees is implicit, so the stiff law (C_i h / m ≈ 16 per module at the
//! defaults) is stable at the 2 ms step; the rolling resistance dissipates by construction
//! (c_i ≥ 0 times the end-of-step lateral speed).

/// One wheel's data for the step's solve (world-aligned frame at the step start).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WheelContact {
    /// j_i: the drive direction's Jacobian, e·u = j·V (1, 1, m).
    pub drive: [f64; 3],
    /// k_i: the lateral direction's Jacobian (1, 1, m).
    pub lateral: [f64; 3],
    /// Coulomb limit μ N_i, N.
    pub limit: f64,
    /// Traction stiffness C_i below the limit, N·s/m.
    pub stiffness: f64,
    /// Secant rolling-resistance damping c_i, N·s/m.
    pub lateral_damping: f64,
    /// a_i: end-of-step wheel speed with no traction, rad/s.
    pub free_speed: f64,
    /// β_i: end-of-step wheel-speed drop per newton of traction, rad/(s·N).
    pub compliance: f64,
}

/// Where a wheel is in the active set.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Grip {
    /// Sticking: traction in the linear law, below μN.
    #[default]
    Stick,
    /// Sliding forward: traction = +μN.
    SlipForward,
    /// Sliding backward: traction = −μN.
    SlipBackward,
}

/// The step's result.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TractionSolution {
    /// V⁺, the centre-of-mass twist the forces produce (m/s, m/s, rad/s), world-aligned.
    pub twist: [f64; 3],
    /// F_i along e_i, N.
    pub traction: Vec<f64>,
    /// L_i along n_i, N.
    pub lateral: Vec<f64>,
    /// ω_i⁺, rad/s.
    pub wheel_speed: Vec<f64>,
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// Solves the symmetric 3×3 system `a x = b` by Cramer's rule (the matrix is SPD here).
fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> [f64; 3] {
    let det3 = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det3(a);
    let mut x = [0.0; 3];
    for (k, xk) in x.iter_mut().enumerate() {
        let mut m = a;
        for (row, &bv) in m.iter_mut().zip(&b) {
            row[k] = bv;
        }
        *xk = det3(m) / d;
    }
    x
}

/// The body's equation for the current active set, solved for V⁺.
fn body_twist(
    wheels: &[WheelContact],
    grip: &[Grip],
    mass: [f64; 3],
    twist: [f64; 3],
    h: f64,
    radius: f64,
) -> [f64; 3] {
    let mut a = [[0.0; 3]; 3];
    let mut b = [0.0; 3];
    for (k, (row, bk)) in a.iter_mut().zip(b.iter_mut()).enumerate() {
        row[k] = mass[k] / h;
        *bk = mass[k] * twist[k] / h;
    }
    for (w, g) in wheels.iter().zip(grip) {
        add_outer(&mut a, w.lateral_damping, w.lateral);
        // Sticking: F = κ (R a − j·V⁺) puts κ j jᵀ on the left and κ R a j on the right.
        let force = match g {
            Grip::Stick => {
                let kappa = sticking_gain(w, radius);
                add_outer(&mut a, kappa, w.drive);
                kappa * radius * w.free_speed
            }
            Grip::SlipForward | Grip::SlipBackward => sliding_force(w, *g),
        };
        for (bk, dk) in b.iter_mut().zip(w.drive) {
            *bk += force * dk;
        }
    }
    solve3(a, b)
}

/// a += k x xᵀ.
fn add_outer(a: &mut [[f64; 3]; 3], k: f64, x: [f64; 3]) {
    for (row, xr) in a.iter_mut().zip(x) {
        for (v, xc) in row.iter_mut().zip(x) {
            *v += k * xr * xc;
        }
    }
}

/// κ_i = C_i / (1 + C_i R β_i), N·s/m.
fn sticking_gain(w: &WheelContact, radius: f64) -> f64 {
    w.stiffness / (1.0 + w.stiffness * radius * w.compliance)
}

fn sliding_force(w: &WheelContact, g: Grip) -> f64 {
    match g {
        Grip::SlipForward => w.limit,
        Grip::SlipBackward => -w.limit,
        Grip::Stick => 0.0,
    }
}

/// Solves one step; `grip` carries the active set in (a warm start) and out.
///
/// `mass` = (m, m, I) in kg, kg, kg·m²; `twist` = V at the step start; `h` the step, s;
/// `radius` the wheel radius, m. A wheel with a zero limit (μ = 0) has no traction.
pub fn solve(
    wheels: &[WheelContact],
    grip: &mut [Grip],
    mass: [f64; 3],
    twist: [f64; 3],
    h: f64,
    radius: f64,
) -> TractionSolution {
    let n = wheels.len();
    for (w, g) in wheels.iter().zip(grip.iter_mut()) {
        if w.limit <= 0.0 && *g == Grip::Stick {
            *g = Grip::SlipForward;
        }
    }
    let mut v = body_twist(wheels, grip, mass, twist, h, radius);
    // Each pass moves every inconsistent wheel; the cap only guards against cycling.
    for _ in 0..(2 * n + 4) {
        let mut changed = false;
        for (w, g) in wheels.iter().zip(grip.iter_mut()) {
            if w.limit <= 0.0 {
                continue;
            }
            match *g {
                Grip::Stick => {
                    let f = sticking_gain(w, radius) * (radius * w.free_speed - dot(w.drive, v));
                    if f.abs() > w.limit {
                        *g = if f > 0.0 {
                            Grip::SlipForward
                        } else {
                            Grip::SlipBackward
                        };
                        changed = true;
                    }
                }
                Grip::SlipForward | Grip::SlipBackward => {
                    let f = sliding_force(w, *g);
                    let slip = radius * (w.free_speed - w.compliance * f) - dot(w.drive, v);
                    if w.stiffness * slip * f.signum() < w.limit {
                        *g = Grip::Stick;
                        changed = true;
                    }
                }
            }
        }
        if !changed {
            break;
        }
        v = body_twist(wheels, grip, mass, twist, h, radius);
    }
    let mut sol = TractionSolution {
        twist: v,
        traction: Vec::with_capacity(n),
        lateral: Vec::with_capacity(n),
        wheel_speed: Vec::with_capacity(n),
    };
    for (w, g) in wheels.iter().zip(grip.iter()) {
        let f = match g {
            Grip::Stick => {
                let f = sticking_gain(w, radius) * (radius * w.free_speed - dot(w.drive, v));
                // Only reached when the cap stopped the iteration: keep the force admissible.
                f.clamp(-w.limit, w.limit)
            }
            _ if w.limit <= 0.0 => 0.0,
            _ => sliding_force(w, *g),
        };
        sol.traction.push(f);
        sol.lateral.push(-w.lateral_damping * dot(w.lateral, v));
        sol.wheel_speed.push(w.free_speed - w.compliance * f);
    }
    sol
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wheel(drive: [f64; 3], limit: f64, free_speed: f64) -> WheelContact {
        WheelContact {
            drive,
            lateral: [-drive[1], drive[0], 0.0],
            limit,
            stiffness: limit / 0.005,
            lateral_damping: 0.5,
            free_speed,
            compliance: 0.005,
        }
    }

    /// The returned state satisfies the body equation, the wheel law and the Coulomb limit.
    fn check(
        wheels: &[WheelContact],
        grip: &[Grip],
        sol: &TractionSolution,
        mass: [f64; 3],
        twist: [f64; 3],
        h: f64,
        r: f64,
    ) {
        for k in 0..3 {
            let lhs = mass[k] * (sol.twist[k] - twist[k]) / h;
            let rhs: f64 = wheels
                .iter()
                .enumerate()
                .map(|(i, w)| w.drive[k] * sol.traction[i] + w.lateral[k] * sol.lateral[i])
                .sum();
            assert!(
                (lhs - rhs).abs() < 1e-9 * (1.0 + lhs.abs()),
                "body row {k}: {lhs} vs {rhs}"
            );
        }
        for (i, w) in wheels.iter().enumerate() {
            let f = sol.traction[i];
            let slip = r * sol.wheel_speed[i] - dot(w.drive, sol.twist);
            assert!(f.abs() <= w.limit * (1.0 + 1e-12));
            match grip[i] {
                Grip::Stick => assert!(
                    (f - w.stiffness * slip).abs() < 1e-9,
                    "stick law, wheel {i}"
                ),
                _ => {
                    assert!((f.abs() - w.limit).abs() < 1e-12);
                    assert!(
                        w.stiffness * slip * f.signum() >= w.limit * (1.0 - 1e-9),
                        "slide consistent, wheel {i}"
                    );
                }
            }
        }
    }

    #[test]
    fn gentle_drive_sticks_and_hard_fight_slides() {
        let (h, r, mass) = (0.002, 0.028, [0.76, 0.76, 0.002]);
        let dirs = [[1.0, 0.0, 0.05], [0.0, 1.0, -0.08], [-0.6, 0.8, 0.03]];
        // Wheel speeds consistent with rest: tiny forces, all stick.
        let wheels: Vec<_> = dirs.iter().map(|&d| wheel(d, 2.0, 0.01)).collect();
        let mut grip = vec![Grip::Stick; 3];
        let sol = solve(&wheels, &mut grip, mass, [0.0; 3], h, r);
        assert!(grip.iter().all(|g| *g == Grip::Stick));
        check(&wheels, &grip, &sol, mass, [0.0; 3], h, r);
        // Two wheels along the same line driven against each other hard: both slide.
        let fight = [
            wheel([1.0, 0.0, 0.0], 0.5, 3.0),
            wheel([1.0, 0.0, 0.0], 0.5, -3.0),
            wheel(dirs[1], 0.5, 0.0),
        ];
        let mut grip = vec![Grip::Stick; 3];
        let sol = solve(&fight, &mut grip, mass, [0.0; 3], h, r);
        assert_eq!(grip[0], Grip::SlipForward);
        assert_eq!(grip[1], Grip::SlipBackward);
        check(&fight, &grip, &sol, mass, [0.0; 3], h, r);
    }

    #[test]
    fn zero_friction_gives_zero_traction_and_free_coasting() {
        let (h, r, mass) = (0.002, 0.028, [1.0, 1.0, 0.01]);
        let mut w = wheel([1.0, 0.0, 0.1], 0.0, 5.0);
        w.lateral_damping = 0.0;
        let mut grip = vec![Grip::Stick];
        let sol = solve(&[w], &mut grip, mass, [0.1, -0.2, 0.3], h, r);
        assert_eq!(sol.traction[0], 0.0);
        assert_eq!(sol.twist, [0.1, -0.2, 0.3]);
        assert_eq!(sol.wheel_speed[0], 5.0);
    }
}
