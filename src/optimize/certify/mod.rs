//! A branch-and-bound certificate of global optimality for the headings (`optimize --certify`).
//!
//! The search runs over boxes of headings θ ∈ [lo, hi] ⊂ [0, π]ⁿ (f is π-periodic in every θ_i),
//! best bound first. On each box a **rigorous** lower bound of f = cond + W·σ_max² is computed; a
//! box whose bound reaches the incumbent's value·(1 − T) is closed, the others are split in two at
//! the middle of one coordinate: among the widest and those half as wide, the one whose term of
//! the box's final floor form (3 below) loses most between the centre and its arc's minimum. The
//! certificate is "proven" when every box is closed, and its
//! `lower_bound` is the smallest bound of the closed and open boxes, so f(θ) ≥ lower_bound holds
//! for every θ.
//!
//! ## Why the box bound is sound
//!
//! Write Ĝ(θ) = R²MᵀM = Σ_i m̂_i(θ_i) m̂_i(θ_i)ᵀ with eigenvalues λ̂₁ ≥ λ̂₂ ≥ λ̂₃; then
//! f = φ(λ̂₁, λ̂₃) with φ(a, b) = √(a/b) + c·a, c = W/R², increasing in a and decreasing in b.
//!
//! 1. For any ρ = Σ_k γ_k v_k v_kᵀ with γ_k ≥ 0 and Σ γ_k|v_k|² ≤ 1, A(θ) = ⟨ρ, Ĝ(θ)⟩ ≤ λ̂₁ (each
//!    v_kᵀĜv_k ≤ λ̂₁|v_k|²); for ρ_B = γ v vᵀ with γ|v|² ≥ 1, B(θ) = ⟨ρ_B, Ĝ(θ)⟩ ≥ λ̂₃. Both are sums
//!    over modules of one-variable functions q_i(θ_i) = k + α cos 2θ_i + β sin 2θ_i, whose minimum
//!    and maximum over an interval are in closed form (`bound.rs`). So on a box A ∈ [A_L, A_U],
//!    B ∈ [B_L, B_U] rigorously, and since λ̂₁ ≥ n/2 always (the translation block has trace n),
//!    f ≥ φ(max(A_L, n/2), B_U): the **simple bound**, first order in the box width.
//! 2. The **joint bound** is second order. f ≥ φ(A, B) by monotonicity. h(a, b) = √(a/b) is not
//!    convex, but h + ½κ(a − a₀)² is convex on the rectangle [A_L, A_U] × [B_L, B_U] once
//!    κ ≥ (1/3)·A_L^(−3/2)·B_L^(−1/2) (its Hessian's determinant is then ≥ 0 and h_bb > 0). A convex
//!    function lies above its tangent plane, so for every (A, B) in the rectangle
//!    h(A, B) ≥ h₀ + h_a(A − a₀) + h_b(B − b₀) − ½κ·max(A − a₀)². Hence
//!    f ≥ const + ⟨(h_a + c)ρ + h_b ρ_B, Ĝ(θ)⟩, a separable sum again, minimized module by module.
//!    At an optimum on a kink (λ̂₁ = λ̂₂) the right ρ mixes the top two eigenvectors; the box
//!    bound maximizes over those mixtures (a 2-parameter compass search from the stationary
//!    density, the separating phase below and the parent box's best density: any choice is
//!    valid, the search only tightens it). The linearization point (a₀, b₀) is the box centre's.
//!    The separating phase φ maximizes the box's lower bound of ⟨ρ, Ĝ⟩ for the pure density
//!    r = 1 (a scan and a golden-section search); near a kink, where the top pair's
//!    off-diagonal part turns across the box, it is far from the centre's φ = 0 and lifts the
//!    simple bound's λ̂₁ ≥ max(n/2, A_L) by c·|z| (`node.rs`).
//! 3. The **floor bound** drops the curvature term: since L₁ = max(n/2, A_L) ≤ λ̂₁ ≤ U₁,
//!    f ≥ c·A + √λ̂₁·B^(−1/2) ≥ (c + p)·A + √L₁·(3/(2√t) − B/(2t^(3/2))) − p·L₁ for any tangent
//!    point t > 0 (B^(−1/2) is convex) and any gain 0 ≤ p ≤ `floor_gain`(L₁, U₁, t) (a line
//!    below √a·b^(−1/2) for all a ∈ [L₁, U₁], b > 0), again a separable form (`node.rs`, searched
//!    over (r, φ, t)). Where that leaves the box open, the search goes on with the top pair's
//!    axes **tilted toward e₃**, v± + τ±e₃ (still a valid ρ once normalized as in 1: nothing
//!    needs the axes orthogonal or unit): near the energy floor the top pair's plane turns
//!    toward e₃ across a box, and λ̂₁ then exceeds the untilted ⟨ρ, Ĝ⟩ by about
//!    |Ĝ_{v,3}|²/(λ̂₁ − λ̂₃), weighted by c ≈ 1,276 in f (a compass search over
//!    (r, φ, t, τ₊, τ₋)).
//!    The **global dual** (`dual.rs`) is the floor bound with one form fixed for the whole
//!    search: the density stationary at a near-optimal point θ* (the incumbent's headings when
//!    given ([`certify_from`]) and the floor problem's dual, each polished onto the kink, later
//!    polished box centres: one set of forms per distinct point), and the same at θ*'s images
//!    under the positions' symmetries. With full circles as arcs it bounds f over the whole
//!    search space, and it proves many formations (the 2×3 rectangle among them) at the root.
//! 4. The box bound is the largest of LB, the global dual, the simple, joint and floor bounds,
//!    and of the parent box's bound (a bound on a box holds on every sub-box). The level test (`level.rs`) runs only on
//!    boxes within 1e-8 of the target, and the density search stops once the box closes.
//! 5. Where a rotation or reflection maps the positions onto themselves and fixes a module, the
//!    root box restricts that module's heading to a fundamental arc (`symmetry.rs`, with the
//!    proof and the allowance subtracted for the positions' rounding).
//!
//! Floating point: the forms are kept as their terms (γ_k, v_k) with the normalizations rounded
//! the safe way, so they are exactly valid ρ; every sum subtracts an explicit allowance for its
//! rounding (`bound.rs`: per module 64ε times the term's scale, plus (n + 2)ε times the sum of
//! magnitudes, doubled), and the combination in step 2 subtracts 8ε times every quantity it adds.
//! Arcs whose minimizer lies within 1e-9 rad of them use the unconstrained minimum, and so do
//! terms flatter than 1e-12 of their scale, so no rounded comparison can overestimate a minimum.
//!
//! Limits: the number of boxes needed grows quickly with n and with how flat f is around the
//! optimum; a certificate that hits `node_limit` is "open" with the best bound reached.
//! The search is single-threaded and deterministic (no clock is read for decisions).

mod bound;
mod dual;
mod level;
mod node;
mod symmetry;

use crate::clock::Instant;
use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::PI;

use crate::objective::Objective;
use node::Bounder;

/// The global dual's point is refreshed from the lowest box centre after this many boxes, then
/// at every power of two.
const DUAL_REFRESH_FIRST: u64 = 16;

/// Default relative tolerance T: proven when lower_bound ≥ objective·(1 − T).
pub const DEFAULT_TOLERANCE: f64 = 1e-9;

/// Default limit on the boxes split.
pub const DEFAULT_NODE_LIMIT: u64 = 200_000;

/// Default box limit per formation of `sweep --certify` (a sweep certifies many formations).
pub const SWEEP_NODE_LIMIT: u64 = 20_000;

/// Settings of [`certify`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CertifySettings {
    /// Relative tolerance T (dimensionless, ≥ 0): proven when the bound is within T·f of f.
    pub tolerance: f64,
    /// Largest number of boxes split before giving up ("open").
    pub node_limit: u64,
}

/// Invalid certificate settings.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CertifyError {
    /// The tolerance must be finite and in [0, 1).
    #[error("certificate tolerance must be a finite number in [0, 1), got {0}")]
    Tolerance(f64),
}

impl CertifySettings {
    /// Settings with relative tolerance T ∈ [0, 1) and a node limit.
    pub fn new(tolerance: f64, node_limit: u64) -> Result<CertifySettings, CertifyError> {
        if !(tolerance.is_finite() && (0.0..1.0).contains(&tolerance)) {
            return Err(CertifyError::Tolerance(tolerance));
        }
        Ok(CertifySettings {
            tolerance,
            node_limit,
        })
    }
}

impl Default for CertifySettings {
    fn default() -> Self {
        CertifySettings {
            tolerance: DEFAULT_TOLERANCE,
            node_limit: DEFAULT_NODE_LIMIT,
        }
    }
}

/// Whether the certificate closed the gap.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CertificateStatus {
    /// lower_bound ≥ objective·(1 − T): the headings are globally optimal to T.
    Proven,
    /// The node limit was reached first (or a better point exists).
    Open,
}

impl CertificateStatus {
    /// Name used in reports: "proven" or "open".
    pub fn name(self) -> &'static str {
        match self {
            CertificateStatus::Proven => "proven",
            CertificateStatus::Open => "open",
        }
    }
}

/// The outcome of the branch and bound.
#[derive(Debug, Clone, PartialEq)]
pub struct Certificate {
    /// "proven" or "open".
    pub status: CertificateStatus,
    /// A certified lower bound of f over all headings (same units as f).
    pub lower_bound: f64,
    /// objective − lower_bound (≥ 0).
    pub gap: f64,
    /// Boxes split.
    pub nodes: u64,
    /// Wall-clock time of the branch and bound, seconds.
    pub elapsed_s: f64,
    /// The tolerance T used.
    pub tolerance: f64,
}

/// What [`certify`] found: the certificate and, when a box centre beat the incumbent, that point.
#[derive(Debug, Clone)]
pub struct CertifyOutcome {
    /// The certificate relative to the incumbent value given.
    pub certificate: Certificate,
    /// The best box centre (headings in radians, f) when it is below the incumbent.
    pub better: Option<(Vec<f64>, f64)>,
}

/// One open box with its bound (ordered smallest bound first, then creation order).
struct OpenBox {
    bound: f64,
    seq: u64,
    lo: Vec<f64>,
    hi: Vec<f64>,
    split: usize,
    hint: node::Hint,
}

impl PartialEq for OpenBox {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for OpenBox {}
impl PartialOrd for OpenBox {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for OpenBox {
    fn cmp(&self, other: &Self) -> Ordering {
        // BinaryHeap is a max-heap: the smallest bound (then the oldest box) is the greatest.
        other
            .bound
            .total_cmp(&self.bound)
            .then(other.seq.cmp(&self.seq))
    }
}

/// The branch-and-bound state.
struct Search<'a> {
    objective: &'a Objective,
    bounder: Bounder,
    incumbent: f64,
    best: Option<(Vec<f64>, f64)>,
    /// The visited box centre with the smallest f (a start for the global dual's point).
    lowest: Option<(Vec<f64>, f64)>,
    closed_min: f64,
    seq: u64,
}

impl Search<'_> {
    /// The level a box must reach to close: the best value known times (1 − tol), plus `pad`.
    fn target(&self, tol: f64, pad: f64) -> f64 {
        self.incumbent
            .min(self.best.as_ref().map_or(f64::INFINITY, |b| b.1))
            * (1.0 - tol)
            + pad
    }

    /// Bounds the box (at least `parent`), tries its centre, and returns it if still open.
    /// Adds the global dual forms of the polished lowest box centre and of the polished centre
    /// of `open` (the box the search is about to split).
    fn refresh_duals(&mut self, open: &OpenBox) {
        let centre: Vec<f64> = open
            .lo
            .iter()
            .zip(&open.hi)
            .map(|(a, b)| 0.5 * (a + b))
            .collect();
        let lowest = self.lowest.as_ref().map(|(t, _)| t.clone());
        for start in lowest.iter().chain(std::iter::once(&centre)) {
            if let Some(theta) = dual::polished(self.objective, start) {
                self.bounder.install_duals(self.objective, &theta);
            }
        }
    }

    fn visit(
        &mut self,
        lo: Vec<f64>,
        hi: Vec<f64>,
        parent: f64,
        target: f64,
        hint: Option<node::Hint>,
    ) -> Option<OpenBox> {
        let centre: Vec<f64> = lo.iter().zip(&hi).map(|(a, b)| 0.5 * (a + b)).collect();
        let value = self.objective.value(&centre);
        if value < self.incumbent && self.best.as_ref().is_none_or(|b| value < b.1) {
            self.best = Some((centre.clone(), value));
        }
        if self.lowest.as_ref().is_none_or(|b| value < b.1) {
            self.lowest = Some((centre.clone(), value));
        }
        let gram = self.objective.scaled_gram(&centre);
        let r = self.bounder.bound(&lo, &hi, &centre, gram, target, hint);
        let bound = r.bound.max(parent);
        self.seq += 1;
        if bound >= target {
            self.closed_min = self.closed_min.min(bound);
            return None;
        }
        Some(OpenBox {
            bound,
            seq: self.seq,
            lo,
            hi,
            split: r.split,
            hint: r.hint,
        })
    }
}

/// Branch and bound for `objective` against the incumbent value `incumbent` (f at the reported
/// headings); see the module docs.
pub fn certify(
    objective: &Objective,
    incumbent: f64,
    settings: &CertifySettings,
) -> CertifyOutcome {
    search(objective, incumbent, None, settings)
}

/// [`certify`] with the incumbent's headings (radians) too: their polished point's global dual
/// forms are installed from the start (the forms of a point at the optimum are the tightest).
pub fn certify_from(
    objective: &Objective,
    incumbent: f64,
    headings: &[f64],
    settings: &CertifySettings,
) -> CertifyOutcome {
    search(objective, incumbent, Some(headings), settings)
}

/// The branch and bound of [`certify`] and [`certify_from`].
fn search(
    objective: &Objective,
    incumbent: f64,
    headings: Option<&[f64]>,
    settings: &CertifySettings,
) -> CertifyOutcome {
    let start = Instant::now();
    let tol = settings.tolerance.max(0.0);
    let mut s = Search {
        objective,
        bounder: Bounder::new(objective),
        incumbent,
        best: None,
        lowest: None,
        closed_min: f64::INFINITY,
        seq: 0,
    };
    let given = headings
        .filter(|h| h.len() == objective.len())
        .and_then(|h| dual::polished(objective, h));
    for theta in given.into_iter().chain(dual::floor_point(objective)) {
        s.bounder.install_duals(objective, &theta);
    }
    let mut heap = BinaryHeap::new();
    let allowance = seed(&mut s, &mut heap, tol);
    // With a reduced root the final bound loses the allowance and a rounding: boxes close above
    // the target by that much, so a proof still reaches it.
    let pad = allowance.map_or(0.0, |a| a + 8.0 * f64::EPSILON * incumbent.abs());
    let target = |s: &Search| s.target(tol, pad);
    let mut nodes = 0u64;
    while let Some(b) = heap.peek() {
        let t = target(&s);
        if b.bound >= t || nodes >= settings.node_limit {
            break;
        }
        let Some(b) = heap.pop() else { break };
        nodes += 1;
        if nodes >= DUAL_REFRESH_FIRST && nodes.is_power_of_two() {
            s.refresh_duals(&b);
        }
        let k = b.split;
        let mid = 0.5 * (b.lo[k] + b.hi[k]);
        let (mut left_hi, mut right_lo) = (b.hi.clone(), b.lo.clone());
        left_hi[k] = mid;
        right_lo[k] = mid;
        for (lo, hi) in [(b.lo, left_hi), (right_lo, b.hi)] {
            if let Some(child) = s.visit(lo, hi, b.bound, t, Some(b.hint)) {
                heap.push(child);
            }
        }
    }
    let open_min = heap.peek().map_or(f64::INFINITY, |b| b.bound);
    let mut searched = open_min.min(s.closed_min).min(incumbent);
    if let Some(a) = allowance {
        searched -= a + 4.0 * f64::EPSILON * searched.abs();
    }
    let lower = searched.max(s.bounder.global.min(incumbent));
    CertifyOutcome {
        certificate: Certificate::new(incumbent, lower, tol, nodes, start),
        better: s.best,
    }
}

/// Above this many modules the root is not reduced (the symmetry search is O(n²), and such
/// formations are only ever proven by the root's bound).
const MAX_SYMMETRY_MODULES: usize = 1024;

/// Bounds the root [0, π]ⁿ; when it stays open and a symmetry of the positions fixes a module,
/// pushes the reduced root instead (`symmetry.rs`) and returns the allowance to subtract from
/// its bound for the positions' rounding.
fn seed(s: &mut Search, heap: &mut BinaryHeap<OpenBox>, tol: f64) -> Option<f64> {
    let n = s.objective.len();
    let full = s.visit(
        vec![0.0; n],
        vec![PI; n],
        f64::NEG_INFINITY,
        s.target(tol, 0.0),
        None,
    )?;
    let budget = s.incumbent - s.bounder.c * s.bounder.half_n;
    let reduced = (n <= MAX_SYMMETRY_MODULES)
        .then(|| symmetry::reduce(&s.objective.positions()))
        .flatten()
        .and_then(|r| symmetry::allowance(r.mismatch, s.bounder.c, n, budget).map(|a| (r, a)));
    let Some((r, a)) = reduced else {
        heap.push(full);
        return None;
    };
    let (mut lo, mut hi) = (vec![0.0; n], vec![PI; n]);
    lo[r.module] = r.lo;
    hi[r.module] = r.hi;
    let t = s.target(tol, a + 8.0 * f64::EPSILON * s.incumbent.abs());
    if let Some(root) = s.visit(lo, hi, full.bound, t, Some(full.hint)) {
        heap.push(root);
    }
    Some(a)
}

impl Certificate {
    /// The certificate of a bound `lower` against `incumbent` with tolerance `tol`.
    fn new(incumbent: f64, lower: f64, tol: f64, nodes: u64, start: Instant) -> Certificate {
        let status = if lower >= incumbent * (1.0 - tol) {
            CertificateStatus::Proven
        } else {
            CertificateStatus::Open
        };
        Certificate {
            status,
            lower_bound: lower,
            gap: incumbent - lower,
            nodes,
            elapsed_s: start.elapsed().as_secs_f64(),
            tolerance: tol,
        }
    }
}
