//! The docked structure: M, its pseudo-inverse M⁺ and its singular values for one heading vector.

use super::SimError;
use crate::formation::Formation;
use crate::objective::{Evaluation, Objective};

/// The largest cond(M) a simulation accepts. M⁺ is formed from the normal equations, so the twist
/// V = M⁺Ω carries a relative rounding error of order ε·cond² (ε = 2.2e-16): 2e-4 at cond = 1e6,
/// which keeps the per-step energy bound meaningful; past it the bound would only test rounding.
pub const MAX_SIMULATED_COND: f64 = 1.0e6;

/// Relative tolerance of the per-step energy bound Σω² ≤ σ_max²‖V‖² (dimensionless): a step fails
/// only when the slack is below −tol·σ_max²‖V‖², with tol = 1e-9 + ε·cond², the rounding of the
/// least-squares twist at this conditioning (measured errors stay below ε·cond²/20).
pub fn bound_tolerance(cond: f64) -> f64 {
    1e-9 + f64::EPSILON * cond * cond
}

/// What the dynamic model needs of a structure beyond M: its module size and its dock list.
#[derive(Debug, Clone, PartialEq)]
pub struct StructureBody {
    /// Docked centre-to-centre distance d, m (the modules are disks of this diameter).
    pub module_diameter: f64,
    /// Docked module pairs (indices into the positions).
    pub docks: Vec<[usize; 2]>,
}

impl StructureBody {
    /// A formation's own body: its `module_diameter` and its docks (declared or inferred at its d).
    pub fn of(formation: &Formation) -> StructureBody {
        StructureBody {
            module_diameter: formation.module_diameter,
            docks: formation.docks.iter().map(|&(a, b)| [a, b]).collect(),
        }
    }
}

/// A rigid structure with fixed wheel headings: rows of M, the pseudo-inverse and singular values.
#[derive(Debug, Clone)]
pub struct Structure {
    positions: Vec<[f64; 2]>,
    body: Option<StructureBody>,
    headings: Vec<f64>,
    wheel_radius: f64,
    rows: Vec<[f64; 3]>,
    /// Column i of M⁺ = (MᵀM)⁻¹Mᵀ (3 × n), so V = Σ_i pinv[i] ω_i.
    pinv: Vec<[f64; 3]>,
    evaluation: Evaluation,
}

impl Structure {
    /// Builds M for `positions` (m, structure frame) and `headings` (rad); errors if rank M < 3.
    pub fn new(
        positions: &[[f64; 2]],
        headings: &[f64],
        wheel_radius: f64,
    ) -> Result<Structure, SimError> {
        if headings.len() != positions.len() {
            return Err(SimError::NoHeadings);
        }
        if let Some(index) = headings.iter().position(|h| !h.is_finite()) {
            let value = headings[index];
            return Err(SimError::NonFiniteHeading { index, value });
        }
        let evaluation = Objective::new(positions, wheel_radius).evaluate_svd(headings);
        if evaluation.rank < 3 {
            return Err(SimError::RankDeficient {
                rank: evaluation.rank,
                sigma_min: evaluation.sigma_min,
                sigma_max: evaluation.sigma_max,
            });
        }
        if evaluation.cond > MAX_SIMULATED_COND {
            return Err(SimError::NearSingular {
                cond: evaluation.cond,
                limit: MAX_SIMULATED_COND,
            });
        }
        let rows: Vec<[f64; 3]> = positions
            .iter()
            .zip(headings)
            .map(|(&r, &t)| crate::kinematics::row(r, t, wheel_radius))
            .collect();
        let mut g = nalgebra::Matrix3::<f64>::zeros();
        for m in &rows {
            let v = nalgebra::Vector3::new(m[0], m[1], m[2]);
            g += v * v.transpose();
        }
        let ginv = g.try_inverse().ok_or(SimError::RankDeficient {
            rank: 2,
            sigma_min: evaluation.sigma_min,
            sigma_max: evaluation.sigma_max,
        })?;
        let pinv = rows
            .iter()
            .map(|m| {
                let c = ginv * nalgebra::Vector3::new(m[0], m[1], m[2]);
                [c[0], c[1], c[2]]
            })
            .collect();
        Ok(Structure {
            positions: positions.to_vec(),
            body: None,
            headings: headings.to_vec(),
            wheel_radius,
            rows,
            pinv,
            evaluation,
        })
    }

    /// The structure of a formation with every heading set (a result file), with the
    /// formation's body (module diameter, docks); errors otherwise.
    pub fn from_formation(formation: &Formation) -> Result<Structure, SimError> {
        let headings = formation.headings().ok_or(SimError::NoHeadings)?;
        Ok(
            Structure::new(&formation.positions(), &headings, formation.wheel_radius)?
                .with_body(Some(StructureBody::of(formation))),
        )
    }

    /// The same structure with this body (`None`: the dynamic model infers docks from the
    /// positions at its settings' module diameter).
    pub fn with_body(mut self, body: Option<StructureBody>) -> Structure {
        self.body = body;
        self
    }

    /// The module diameter and docks the dynamic model builds, when known.
    pub fn body(&self) -> Option<&StructureBody> {
        self.body.as_ref()
    }

    /// Number of modules n.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Always false: a structure has at least three modules (M has rank 3).
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Module positions r_i, metres, structure frame.
    pub fn positions(&self) -> &[[f64; 2]] {
        &self.positions
    }

    /// Wheel headings θ_i, radians, structure frame.
    pub fn headings(&self) -> &[f64] {
        &self.headings
    }

    /// Omni-wheel radius R, metres.
    pub fn wheel_radius(&self) -> f64 {
        self.wheel_radius
    }

    /// Rows of M (1/m, 1/m, 1).
    pub fn rows(&self) -> &[[f64; 3]] {
        &self.rows
    }

    /// cond(M), σ_max, σ_min (from faer's SVD) and the objective f.
    pub fn evaluation(&self) -> &Evaluation {
        &self.evaluation
    }

    /// σ_max(M)², the worst-case Σω² per unit ‖V‖² (1/m² for translation).
    pub fn sigma_max_sq(&self) -> f64 {
        self.evaluation.sigma_max * self.evaluation.sigma_max
    }

    /// Ω = M V (rad/s) for the structure-frame twist `v` = (v_x, v_y, ψ̇); writes `out`.
    #[inline]
    pub fn wheel_speeds(&self, v: [f64; 3], out: &mut [f64]) {
        wheel_speeds_of(&self.rows, v, out);
    }

    /// The least-squares twist V = M⁺ Ω produced by wheel speeds `omega` (rad/s).
    #[inline]
    pub fn twist(&self, omega: &[f64]) -> [f64; 3] {
        twist_of(&self.pinv, omega)
    }

    /// Columns of M⁺ = (MᵀM)⁻¹Mᵀ, one per wheel (m, m, 1 per rad).
    pub(crate) fn pinv(&self) -> &[[f64; 3]] {
        &self.pinv
    }
}

/// Ω = M V (rad/s) for the rows of M (`rows`) and the structure-frame twist `v`; writes `out`.
#[inline(always)]
pub(crate) fn wheel_speeds_of(rows: &[[f64; 3]], v: [f64; 3], out: &mut [f64]) {
    for (o, m) in out.iter_mut().zip(rows) {
        *o = m[0] * v[0] + m[1] * v[1] + m[2] * v[2];
    }
}

/// V = M⁺ Ω for the columns of M⁺ (`pinv`) and the wheel speeds `omega` (rad/s).
#[inline(always)]
pub(crate) fn twist_of(pinv: &[[f64; 3]], omega: &[f64]) -> [f64; 3] {
    let mut v = [0.0; 3];
    for (c, &w) in pinv.iter().zip(omega) {
        v[0] += c[0] * w;
        v[1] += c[1] * w;
        v[2] += c[2] * w;
    }
    v
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// The paper's 2×3 rectangle (d = 0.1 m) with a full-rank heading set.
    pub(crate) fn rectangle() -> Structure {
        let pos: Vec<[f64; 2]> = (0..6)
            .map(|i| [(i % 3) as f64 * 0.1 - 0.1, (i / 3) as f64 * 0.1 - 0.05])
            .collect();
        let th = [0.3, 1.9, 2.6, 0.8, 1.2, 2.2];
        Structure::new(&pos, &th, 0.028).unwrap()
    }

    #[test]
    fn pseudo_inverse_recovers_the_twist() {
        let s = rectangle();
        let v = [0.03, -0.01, 0.2];
        let mut w = vec![0.0; 6];
        s.wheel_speeds(v, &mut w);
        let back = s.twist(&w);
        for c in 0..3 {
            assert!((back[c] - v[c]).abs() < 1e-14, "{back:?}");
        }
    }

    #[test]
    fn rank_deficient_headings_are_refused() {
        // Radial wheels cannot rotate the structure: column 3 of M is zero.
        let pos: [[f64; 2]; 3] = [[0.1, 0.0], [-0.05, 0.0866], [-0.05, -0.0866]];
        let th: Vec<f64> = pos.iter().map(|p| p[1].atan2(p[0])).collect();
        let e = Structure::new(&pos, &th, 0.028).unwrap_err();
        assert!(matches!(e, SimError::RankDeficient { rank: 2, .. }), "{e}");
        assert!(e.to_string().contains("cannot follow a 3-DoF path"));
    }
}
