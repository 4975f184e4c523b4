//! Magnetic dock loads: statics on the dock graph.
//!
//! Every module j is a node loaded by a wrench W_j = (f_x, f_y, τ) about its own centre r_j:
//! wheel traction and rolling resistance, contact forces from the object, and its d'Alembert
//! inertial force −m_j a_j and torque −I_j α. A dock e between modules a and b transmits a
//! wrench w_e = (f, τ) at its face point p_e = (r_a + r_b)/2: +w_e on b, −w_e on a, so node
//! b's equation gains f and τ + (p_e − r_b) × f. Equilibrium of every node is A w = −W
//! (3n equations, 3E unknowns). On a tree the solution is unique; on a graph with cycles it is
//! statically indeterminate, and the split is that of an elastic structure: each dock is a
//! spring at its face between two rigid modules, translational stiffness k_a (along and across
//! the face) and bending stiffness k_θ, so w_e = K_e δ_e with δ_e the relative displacement and
//! rotation of the two modules at the face. Compatibility is δ = −Aᵀu (u the module
//! displacements), equilibrium A K (−Aᵀ u) = −W, so
//!
//! ```text
//! w = −K Aᵀ (A K Aᵀ)⁺ W
//! ```
//!
//! (the pseudo-inverse drops the three rigid motions). On a tree this is the unique static
//! solution whatever K; on loops only the ratio k_θ / k_a (m²) matters. Moments are scaled by
//! the module radius ρ inside the solve so forces and moments weigh alike. A and K are
//! constant in the structure frame, so the solve matrix is computed once.
//!
//! Per dock we report the tension −f·û_ab (û_ab the unit vector from a to b: positive when a
//! pulls b towards itself; compression is carried by the faces and never fails) and the
//! bending ("shear") moment |τ|, and compare them with the paper's 1.29 N and 8.39 N·mm.
//! The shear *force* along the face has no limit in the paper and is not checked.

use crate::math;
use nalgebra::DMatrix;

use super::PhysicsError;

/// One dock's load at one instant.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct DockLoad {
    /// Tensile force pulling the two modules apart, N (negative: compression).
    pub tension: f64,
    /// Magnitude of the bending moment across the dock, N·m.
    pub shear_torque: f64,
}

/// The dock graph of a structure and its static solve.
#[derive(Debug, Clone)]
pub struct DockGraph {
    /// Docked pairs (a, b), a < b, in the order loads are reported.
    pub pairs: Vec<[usize; 2]>,
    /// Unit vectors from a to b in the structure frame.
    axes: Vec<[f64; 2]>,
    /// −A⁺ with moment unknowns scaled back to N·m (3E × 3n), [`DOCKS_PER_GROUP`] docks at a
    /// time: entry `solve[g·3n + c][3d + r]` is row 3(g·DOCKS_PER_GROUP + d) + r, column c (zero
    /// past the last dock), so a group's loads are a few vector operations per column.
    solve: Vec<[f64; GROUP_ROWS]>,
}

/// Pairs of modules whose centres are one diameter apart within `tolerance`·d.
pub fn infer_docks(positions: &[[f64; 2]], diameter: f64, tolerance: f64) -> Vec<[usize; 2]> {
    let mut pairs = Vec::new();
    for a in 0..positions.len() {
        for b in a + 1..positions.len() {
            let d = math::hypot(
                positions[b][0] - positions[a][0],
                positions[b][1] - positions[a][1],
            );
            if (d - diameter).abs() <= tolerance * diameter {
                pairs.push([a, b]);
            }
        }
    }
    pairs
}

/// −K Aᵀ (A K Aᵀ)⁺ for the equilibrium matrix `a` (3n × 3E, moment unknowns divided by
/// `lever`) and K = diag(1, 1, `bending`) per dock, with the moment rows of the result scaled
/// back to N·m. The pseudo-inverse is formed as (A K Aᵀ + R Rᵀ)⁻¹ with R the three rigid
/// motions of the modules at `positions` (the null space of Aᵀ on a connected graph): on
/// self-equilibrated loads the two agree, and the Cholesky solve is exact to rounding where
/// an SVD-based pseudo-inverse left residuals of 1e-5 of the load.
fn elastic_solve(
    a: &DMatrix<f64>,
    positions: &[[f64; 2]],
    bending: f64,
    lever: f64,
) -> Option<DMatrix<f64>> {
    let (rows, cols) = a.shape();
    let mut ka = a.transpose();
    for k in 0..cols / 3 {
        for c in 0..rows {
            ka[(3 * k + 2, c)] *= bending;
        }
    }
    let mut m = a * &ka;
    // Rigid motions: translations along x and y, rotation about the origin.
    let mut r = DMatrix::<f64>::zeros(rows, 3);
    for (j, p) in positions.iter().enumerate() {
        r[(3 * j, 0)] = 1.0;
        r[(3 * j + 1, 1)] = 1.0;
        r[(3 * j, 2)] = -p[1];
        r[(3 * j + 1, 2)] = p[0];
        r[(3 * j + 2, 2)] = 1.0;
    }
    m += &r * r.transpose();
    let inverse = m.cholesky()?.inverse();
    let mut solve = -(ka * inverse);
    for k in 0..cols / 3 {
        for c in 0..rows {
            solve[(3 * k + 2, c)] *= lever;
        }
    }
    Some(solve)
}

/// Whether the pairs connect all `n` modules.
fn connected(n: usize, pairs: &[[usize; 2]]) -> bool {
    let mut seen = vec![false; n];
    let mut stack = vec![0];
    seen[0] = true;
    while let Some(j) = stack.pop() {
        for p in pairs {
            let other = if p[0] == j {
                p[1]
            } else if p[1] == j {
                p[0]
            } else {
                continue;
            };
            if !seen[other] {
                seen[other] = true;
                stack.push(other);
            }
        }
    }
    seen.into_iter().all(|s| s)
}

impl DockGraph {
    /// Builds the graph for modules at `positions` (structure frame, m) of diameter `diameter` m
    /// whose docks have translational stiffness `stiffness[0]` (N/m) and bending stiffness
    /// `stiffness[1]` (N·m/rad).
    ///
    /// Errors when a pair names a missing module, pairs a module with itself, the docks do
    /// not connect every module (a single rigid body needs a connected dock graph), or a
    /// stiffness is not a finite number > 0.
    pub fn new(
        positions: &[[f64; 2]],
        pairs: &[[usize; 2]],
        diameter: f64,
        stiffness: [f64; 2],
    ) -> Result<DockGraph, PhysicsError> {
        let n = positions.len();
        let bad = |message: String| PhysicsError::Structure { message };
        let mut sorted = Vec::with_capacity(pairs.len());
        for &[a, b] in pairs {
            if a >= n || b >= n || a == b {
                return Err(bad(format!(
                    "dock [{a}, {b}] does not join two of the {n} modules"
                )));
            }
            sorted.push([a.min(b), a.max(b)]);
        }
        sorted.sort_unstable();
        sorted.dedup();
        if n > 1 && !connected(n, &sorted) {
            return Err(bad(
                "the docks do not connect every module into one structure".into(),
            ));
        }
        if stiffness.iter().any(|k| !(k.is_finite() && *k > 0.0)) {
            return Err(bad(format!(
                "dock stiffnesses {stiffness:?} must be finite numbers > 0"
            )));
        }
        let lever = 0.5 * diameter;
        // K in the scaled unknowns (f, f, τ/ρ) relative to k_a: 1, 1 and k_θ / (k_a ρ²).
        let bending = stiffness[1] / (stiffness[0] * lever * lever);
        let e = sorted.len();
        let mut a = DMatrix::<f64>::zeros(3 * n, 3 * e);
        let mut axes = Vec::with_capacity(e);
        for (k, &[ia, ib]) in sorted.iter().enumerate() {
            let (ra, rb) = (positions[ia], positions[ib]);
            let mid = [0.5 * (ra[0] + rb[0]), 0.5 * (ra[1] + rb[1])];
            for (node, sign) in [(ib, 1.0), (ia, -1.0)] {
                let arm = [mid[0] - positions[node][0], mid[1] - positions[node][1]];
                a[(3 * node, 3 * k)] = sign;
                a[(3 * node + 1, 3 * k + 1)] = sign;
                // τ + arm × f, with the moment unknown scaled by the lever.
                a[(3 * node + 2, 3 * k)] = -sign * arm[1];
                a[(3 * node + 2, 3 * k + 1)] = sign * arm[0];
                a[(3 * node + 2, 3 * k + 2)] = sign * lever;
            }
            let len = math::hypot(rb[0] - ra[0], rb[1] - ra[1]);
            axes.push([(rb[0] - ra[0]) / len, (rb[1] - ra[1]) / len]);
        }
        let solve = if e == 0 {
            DMatrix::zeros(0, 3 * n)
        } else {
            elastic_solve(&a, positions, bending, lever)
                .ok_or_else(|| bad("dock statics: singular stiffness matrix".into()))?
        };
        let solve = grouped(&solve);
        Ok(DockGraph {
            pairs: sorted,
            axes,
            solve,
        })
    }

    /// Dock loads for node wrenches `wrenches` (structure frame: N, N, N·m about each centre, one
    /// per module); writes `out`.
    ///
    /// Each unknown is Σ_j (s₀w_j,x + s₁w_j,y + s₂τ_j) summed in module order, the same operations
    /// in every lane of a group (so the same bits as one row at a time).
    pub fn loads(&self, wrenches: &[[f64; 3]], out: &mut [DockLoad]) {
        let width = 3 * wrenches.len();
        if width == 0 {
            return;
        }
        let groups = self.solve.chunks_exact(width);
        for ((loads, axes), cols) in out
            .chunks_mut(DOCKS_PER_GROUP)
            .zip(self.axes.chunks(DOCKS_PER_GROUP))
            .zip(groups)
        {
            let mut acc = column_terms(&cols[0..3], wrenches[0]);
            for (wj, c) in wrenches.iter().zip(cols.chunks_exact(3)).skip(1) {
                let t = column_terms(c, *wj);
                for (a, t) in acc.iter_mut().zip(t) {
                    *a += t;
                }
            }
            for ((load, u), w) in loads.iter_mut().zip(axes).zip(acc.chunks_exact(3)) {
                *load = DockLoad {
                    tension: -(w[0] * u[0] + w[1] * u[1]),
                    shear_torque: w[2].abs(),
                };
            }
        }
    }
}

/// Docks per group of [`DockGraph`]'s solve (12 unknowns: three AVX2 registers of f64).
const DOCKS_PER_GROUP: usize = 4;

/// Unknowns per group.
const GROUP_ROWS: usize = 3 * DOCKS_PER_GROUP;

/// One module's terms s₀w_x + s₁w_y + s₂τ in every lane of a group (`c`: its three columns).
#[inline(always)]
fn column_terms(c: &[[f64; GROUP_ROWS]], w: [f64; 3]) -> [f64; GROUP_ROWS] {
    let mut t = [0.0; GROUP_ROWS];
    for l in 0..GROUP_ROWS {
        t[l] = c[0][l] * w[0] + c[1][l] * w[1] + c[2][l] * w[2];
    }
    t
}

/// The 3E × 3n solve matrix in [`DockGraph::solve`]'s grouped layout.
fn grouped(solve: &DMatrix<f64>) -> Vec<[f64; GROUP_ROWS]> {
    let (rows, cols) = (solve.nrows(), solve.ncols());
    let mut out = Vec::new();
    for g in 0..rows.div_ceil(GROUP_ROWS) {
        for c in 0..cols {
            let mut lane = [0.0; GROUP_ROWS];
            for (l, v) in lane.iter_mut().enumerate() {
                let row = g * GROUP_ROWS + l;
                if row < rows {
                    *v = solve[(row, c)];
                }
            }
            out.push(lane);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Stiffnesses with k_θ = k_a ρ² at ρ = 0.05 m: forces and scaled moments weigh alike.
    const LEAST_NORM: [f64; 2] = [1.0, 0.0025];

    /// Loads of `pairs` at `p` under node wrenches `w` for dock stiffnesses `k`.
    fn loads_with(
        p: &[[f64; 2]],
        pairs: &[[usize; 2]],
        w: &[[f64; 3]],
        k: [f64; 2],
    ) -> Vec<DockLoad> {
        let g = DockGraph::new(p, pairs, 0.1, k).unwrap();
        let mut out = vec![DockLoad::default(); g.pairs.len()];
        g.loads(w, &mut out);
        out
    }

    /// A self-equilibrated set of node wrenches on modules at `p` (zero net force and moment).
    fn balanced(p: &[[f64; 2]]) -> Vec<[f64; 3]> {
        let n = p.len();
        let mut w: Vec<[f64; 3]> = (0..n)
            .map(|j| {
                let t = j as f64;
                [
                    0.3 * (1.3 * t).sin(),
                    -0.2 * (0.7 * t).cos(),
                    1e-3 * (t - 1.5),
                ]
            })
            .collect();
        // Remove the net force equally, then the net moment with a pair of forces on 0 and 1.
        let f: [f64; 2] = w.iter().fold([0.0; 2], |a, x| [a[0] + x[0], a[1] + x[1]]);
        for x in w.iter_mut() {
            x[0] -= f[0] / n as f64;
            x[1] -= f[1] / n as f64;
        }
        let m: f64 = w
            .iter()
            .zip(p)
            .map(|(x, r)| x[2] + r[0] * x[1] - r[1] * x[0])
            .sum();
        w[0][2] -= m;
        w
    }

    #[test]
    fn a_chain_gives_the_same_loads_for_any_dock_stiffness() {
        // An L of five (no loops): the statics are determinate.
        let p = [[0.0, 0.0], [0.1, 0.0], [0.2, 0.0], [0.3, 0.0], [0.0, 0.1]];
        let pairs = infer_docks(&p, 0.1, 0.01);
        assert_eq!(pairs.len(), 4);
        let w = balanced(&p);
        let a = loads_with(&p, &pairs, &w, [1.0e4, 0.42]);
        for k in [LEAST_NORM, [1.0, 100.0], [1.0e5, 1.0]] {
            let b = loads_with(&p, &pairs, &w, k);
            for (x, y) in a.iter().zip(&b) {
                assert!(
                    (x.tension - y.tension).abs() < 1e-9,
                    "{k:?}: {x:?} vs {y:?}"
                );
                assert!(
                    (x.shear_torque - y.shear_torque).abs() < 1e-12,
                    "{k:?}: {x:?} vs {y:?}"
                );
            }
        }
        assert!(a
            .iter()
            .any(|l| l.tension.abs() > 0.01 && l.shear_torque > 1e-4));
    }

    #[test]
    fn a_loop_splits_its_load_by_the_docks_compliance() {
        // The 2×3 rectangle has two loops: softer bending sends the moment into axial pairs.
        let p: Vec<[f64; 2]> = (0..6)
            .map(|i| [(i % 3) as f64 * 0.1, (i / 3) as f64 * 0.1])
            .collect();
        let pairs = infer_docks(&p, 0.1, 0.01);
        assert_eq!(pairs.len(), 7);
        let w = balanced(&p);
        let stiff = loads_with(&p, &pairs, &w, [1.0e4, 25.0]);
        let soft = loads_with(&p, &pairs, &w, [1.0e4, 0.42]);
        let peak = |l: &[DockLoad]| l.iter().fold(0.0f64, |m, x| m.max(x.shear_torque));
        assert!(peak(&soft) < peak(&stiff), "{soft:?} vs {stiff:?}");
        // Only the ratio matters: scaling both stiffnesses changes nothing.
        let scaled = loads_with(&p, &pairs, &w, [1.0e7, 420.0]);
        for (x, y) in soft.iter().zip(&scaled) {
            assert!(
                (x.tension - y.tension).abs() < 1e-9
                    && (x.shear_torque - y.shear_torque).abs() < 1e-12
            );
        }
    }

    #[test]
    fn a_chain_carries_the_end_loads_exactly() {
        // Three modules on the x axis; the end modules pulled outwards by 1 N, the middle held.
        let p = [[-0.1, 0.0], [0.0, 0.0], [0.1, 0.0]];
        let g = DockGraph::new(&p, &infer_docks(&p, 0.1, 0.01), 0.1, LEAST_NORM).unwrap();
        assert_eq!(g.pairs, vec![[0, 1], [1, 2]]);
        let mut out = [DockLoad::default(); 2];
        g.loads(
            &[[-1.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0]],
            &mut out,
        );
        for l in out {
            assert!((l.tension - 1.0).abs() < 1e-9, "{l:?}");
            assert!(l.shear_torque < 1e-9);
        }
        // A sideways force on module 2 balanced at module 0: the moment grows towards module 0.
        g.loads(
            &[[0.0, -1.0, -0.2], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            &mut out,
        );
        assert!((out[1].shear_torque - 0.05).abs() < 1e-9, "{:?}", out[1]);
        assert!((out[0].shear_torque - 0.15).abs() < 1e-9, "{:?}", out[0]);
    }

    #[test]
    fn a_ring_splits_its_load_symmetrically_and_a_disconnected_set_is_rejected() {
        let d = 0.1;
        let p: Vec<[f64; 2]> = (0..6)
            .map(|k| {
                let a = k as f64 * std::f64::consts::FRAC_PI_3;
                [d * a.cos(), d * a.sin()]
            })
            .collect();
        let pairs = infer_docks(&p, d, 0.01);
        assert_eq!(pairs.len(), 6);
        let g = DockGraph::new(&p, &pairs, d, LEAST_NORM).unwrap();
        // Opposite modules 0 and 3 pulled apart: both paths around the ring share the load.
        let mut w = vec![[0.0; 3]; 6];
        w[0] = [1.0, 0.0, 0.0];
        w[3] = [-1.0, 0.0, 0.0];
        let mut out = vec![DockLoad::default(); 6];
        g.loads(&w, &mut out);
        let t01 = out[g.pairs.iter().position(|p| *p == [0, 1]).unwrap()];
        let t05 = out[g.pairs.iter().position(|p| *p == [0, 5]).unwrap()];
        assert!((t01.tension - t05.tension).abs() < 1e-9);
        assert!((t01.shear_torque - t05.shear_torque).abs() < 1e-9);
        assert!(t01.tension > 0.0);
        let far = [[0.0, 0.0], [0.1, 0.0], [0.5, 0.0]];
        assert!(DockGraph::new(&far, &infer_docks(&far, 0.1, 0.01), 0.1, LEAST_NORM).is_err());
        assert!(DockGraph::new(&p, &pairs, d, [1.0, 0.0]).is_err());
    }

    /// Entry (row, c) of the solve matrix, read back from the grouped layout.
    fn entry(g: &DockGraph, n: usize, row: usize, c: usize) -> f64 {
        g.solve[(row / GROUP_ROWS) * 3 * n + c][row % GROUP_ROWS]
    }

    #[test]
    fn grouped_loads_equal_the_row_by_row_sums_bit_for_bit() {
        // A 3×4 grid (17 docks: five groups, the last one short), the 2×3 rectangle (7) and a
        // chain of three (2): each unknown summed one row at a time in module order.
        let grid = |rows: usize, cols: usize| -> Vec<[f64; 2]> {
            (0..rows * cols)
                .map(|i| [0.1 * (i % cols) as f64, 0.1 * (i / cols) as f64])
                .collect()
        };
        for p in [grid(3, 4), grid(2, 3), grid(1, 3)] {
            let n = p.len();
            let pairs = infer_docks(&p, 0.1, 0.01);
            let g = DockGraph::new(&p, &pairs, 0.1, [1.0e4, 0.42]).unwrap();
            let w = balanced(&p);
            let mut out = vec![DockLoad::default(); g.pairs.len()];
            g.loads(&w, &mut out);
            for (k, load) in out.iter().enumerate() {
                let u: [f64; 3] = std::array::from_fn(|r| {
                    (0..n)
                        .map(|j| {
                            entry(&g, n, 3 * k + r, 3 * j) * w[j][0]
                                + entry(&g, n, 3 * k + r, 3 * j + 1) * w[j][1]
                                + entry(&g, n, 3 * k + r, 3 * j + 2) * w[j][2]
                        })
                        .sum()
                });
                let axis = g.axes[k];
                assert_eq!(load.tension, -(u[0] * axis[0] + u[1] * axis[1]), "dock {k}");
                assert_eq!(load.shear_torque, u[2].abs(), "dock {k}");
            }
        }
    }

    #[test]
    fn the_grouped_layout_keeps_every_entry_and_pads_with_zeros() {
        let m = DMatrix::<f64>::from_fn(7, 5, |r, c| (r * 5 + c) as f64 + 0.5);
        let g = grouped(&m);
        assert_eq!(g.len(), 5);
        for r in 0..GROUP_ROWS {
            for c in 0..5 {
                let want = if r < 7 { m[(r, c)] } else { 0.0 };
                assert_eq!(g[c][r], want);
            }
        }
    }
}
