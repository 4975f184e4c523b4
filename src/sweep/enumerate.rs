//! Exhaustive enumeration of free lattice animals: polyhexes (connected sets of points of the
//! triangular lattice, 6 neighbours at 60° steps) and polyominoes (square grid, 4 neighbours).
//!
//! Fixed animals (distinct up to translation only) are generated exactly once each with
//! Redelmeier's algorithm: cells are restricted to the half plane `r > 0 || (r == 0 && q >= 0)`,
//! the origin is always the first cell, and an "untried" set grows by the not-yet-seen
//! neighbours of each added cell. A fixed animal is reported only when it is the canonical
//! representative of its free class: its cell list, sorted by (r, q) and translated so the first
//! cell is the origin, is lexicographically no greater than that of any of its images under the
//! lattice's point group (12 elements for the triangular lattice, 8 for the square grid). No set
//! of shapes is kept, so memory stays O(n²) and shapes stream out in a deterministic order.

/// Which lattice a shape family lives on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Lattice {
    /// Triangular lattice of points (6 neighbours at 60° steps), axial coordinates (q, r).
    Triangular,
    /// Square grid (4 neighbours at 90° steps), coordinates (x, y).
    Square,
}

/// A 2×2 integer matrix [a, b, c, d] mapping (q, r) ↦ (a·q + b·r, c·q + d·r).
type Mat = [i32; 4];

impl Lattice {
    /// Lattice-coordinate offsets of a cell's neighbours.
    fn neighbours(self) -> &'static [(i32, i32)] {
        match self {
            Lattice::Triangular => &[(1, 0), (-1, 0), (0, 1), (0, -1), (1, -1), (-1, 1)],
            Lattice::Square => &[(1, 0), (-1, 0), (0, 1), (0, -1)],
        }
    }

    /// The point group as integer matrices on lattice coordinates, identity first.
    fn symmetries(self) -> Vec<Mat> {
        // Rotation by one dock angle and the reflection across the x axis.
        let (rot, refl, order): (Mat, Mat, usize) = match self {
            // 60°: q-unit (1, 0) ↦ r-unit (0, 1), r-unit ↦ (-1, 1); mirror: r-unit ↦ (1, -1).
            Lattice::Triangular => ([0, -1, 1, 1], [1, 1, 0, -1], 6),
            Lattice::Square => ([0, -1, 1, 0], [1, 0, 0, -1], 4),
        };
        let mut out = Vec::with_capacity(2 * order);
        let mut m: Mat = [1, 0, 0, 1];
        for _ in 0..order {
            out.push(m);
            out.push(mat_mul(m, refl));
            m = mat_mul(rot, m);
        }
        out
    }
}

/// Matrix product x·y (apply y first).
fn mat_mul(x: Mat, y: Mat) -> Mat {
    [
        x[0] * y[0] + x[1] * y[2],
        x[0] * y[1] + x[1] * y[3],
        x[2] * y[0] + x[3] * y[2],
        x[2] * y[1] + x[3] * y[3],
    ]
}

/// Key scale: key(q, r) = r·KEY_M + q orders cells by (r, q) and is linear in (q, r).
const KEY_M: i64 = 1 << 20;

/// Redelmeier's algorithm over fixed animals of n cells on a padded grid.
struct Walker {
    /// Number of cells per animal.
    n: usize,
    /// Neighbour offsets as grid-index deltas.
    nbr: Vec<isize>,
    /// Cells already in, or once offered to, the current animal, plus the forbidden half plane.
    seen: Vec<bool>,
    /// Lattice q of each grid index.
    gq: Vec<i32>,
    /// Lattice r of each grid index.
    gr: Vec<i32>,
    /// Untried sets, one block of `cap` entries per depth.
    untried: Vec<usize>,
    /// Capacity of one untried block.
    cap: usize,
    /// q of the cells placed so far, by depth.
    qs: Vec<i32>,
    /// r of the cells placed so far, by depth.
    rs: Vec<i32>,
}

impl Walker {
    fn new(lattice: Lattice, n: usize) -> Self {
        let ni = i32::try_from(n).expect("animal size fits in i32");
        // q ∈ [-(n+1), n+1], r ∈ [-1, n+1]: every reachable cell has |q|, r ≤ n - 1.
        let w = 2 * ni + 3;
        let h = ni + 3;
        let size = (w * h) as usize;
        let (co, ro) = (ni + 1, 1);
        let index = |q: i32, r: i32| ((r + ro) * w + (q + co)) as usize;
        let mut gq = vec![0; size];
        let mut gr = vec![0; size];
        let mut seen = vec![false; size];
        for r in -1..=ni + 1 {
            for q in -(ni + 1)..=ni + 1 {
                let i = index(q, r);
                gq[i] = q;
                gr[i] = r;
                let border = r == -1 || r == ni + 1 || q.abs() == ni + 1;
                seen[i] = border || (r == 0 && q < 0);
            }
        }
        let nbr: Vec<isize> = lattice
            .neighbours()
            .iter()
            .map(|&(dq, dr)| (dr * w + dq) as isize)
            .collect();
        let cap = nbr.len() * n + 1;
        let mut untried = vec![0; cap * n];
        let origin = index(0, 0);
        seen[origin] = true;
        untried[0] = origin;
        Walker {
            n,
            nbr,
            seen,
            gq,
            gr,
            untried,
            cap,
            qs: vec![0; n],
            rs: vec![0; n],
        }
    }

    /// Calls `leaf(qs, rs)` once per fixed animal (origin first, cells in generation order).
    fn run<F: FnMut(&[i32], &[i32])>(&mut self, leaf: &mut F) {
        if self.n > 0 {
            self.rec(0, 1, leaf);
        }
    }

    fn rec<F: FnMut(&[i32], &[i32])>(&mut self, depth: usize, len: usize, leaf: &mut F) {
        let base = depth * self.cap;
        let last = depth + 1 == self.n;
        for i in 0..len {
            let c = self.untried[base + i];
            self.qs[depth] = self.gq[c];
            self.rs[depth] = self.gr[c];
            if last {
                leaf(&self.qs, &self.rs);
                continue;
            }
            // Child's untried set: the entries after c, then c's new neighbours.
            let child = base + self.cap;
            let rest = len - i - 1;
            self.untried.copy_within(base + i + 1..base + len, child);
            let mut clen = rest;
            for k in 0..self.nbr.len() {
                let nb = c.wrapping_add_signed(self.nbr[k]);
                if !self.seen[nb] {
                    self.seen[nb] = true;
                    self.untried[child + clen] = nb;
                    clen += 1;
                }
            }
            self.rec(depth + 1, clen, leaf);
            for j in rest..clen {
                let nb = self.untried[child + j];
                self.seen[nb] = false;
            }
        }
    }
}

/// Canonical-representative test against the non-identity point-group images.
struct Canon {
    /// Per image, key multipliers (A, B) with key(image of (q, r)) = q·A + r·B.
    mults: Vec<(i64, i64)>,
    /// Sorted, origin-relative keys of the shape itself.
    id: Vec<i64>,
    /// Scratch keys of one image.
    img: Vec<i64>,
}

impl Canon {
    fn new(lattice: Lattice, n: usize) -> Self {
        let mults = lattice.symmetries()[1..]
            .iter()
            .map(|&[a, b, c, d]| {
                let (a, b, c, d) = (a as i64, b as i64, c as i64, d as i64);
                (c * KEY_M + a, d * KEY_M + b)
            })
            .collect();
        Canon {
            mults,
            id: vec![0; n],
            img: vec![0; n],
        }
    }

    /// True when no image of the shape has a lexicographically smaller normal form.
    fn is_canonical(&mut self, qs: &[i32], rs: &[i32]) -> bool {
        let n = qs.len();
        for i in 0..n {
            self.id[i] = rs[i] as i64 * KEY_M + qs[i] as i64;
        }
        self.id.sort_unstable();
        let base = self.id[0];
        for x in &mut self.id {
            *x -= base;
        }
        for &(a, b) in &self.mults {
            for i in 0..n {
                self.img[i] = qs[i] as i64 * a + rs[i] as i64 * b;
            }
            self.img.sort_unstable();
            let m = self.img[0];
            for i in 1..n {
                let v = self.img[i] - m;
                if v != self.id[i] {
                    if v < self.id[i] {
                        return false;
                    }
                    break;
                }
            }
        }
        true
    }
}

/// Calls `visit` once per free shape of n cells, with the cells as integer lattice coordinates (axial (q, r) for triangular, (x, y) for square), in a deterministic order.
///
/// Each shape is its canonical form: cells sorted by (r, q), the first one at the origin. n = 0
/// gives no shapes.
pub fn for_each_free(lattice: Lattice, n: usize, mut visit: impl FnMut(&[(i32, i32)])) {
    if n == 0 {
        return;
    }
    let mut walker = Walker::new(lattice, n);
    let mut canon = Canon::new(lattice, n);
    let mut out: Vec<(i32, i32)> = Vec::with_capacity(n);
    walker.run(&mut |qs: &[i32], rs: &[i32]| {
        if canon.is_canonical(qs, rs) {
            out.clear();
            out.extend(qs.iter().copied().zip(rs.iter().copied()));
            out.sort_unstable_by_key(|&(q, r)| (r, q));
            visit(&out);
        }
    });
}

/// All free shapes of n cells (collects for_each_free).
pub fn free_shapes(lattice: Lattice, n: usize) -> Vec<Vec<(i32, i32)>> {
    let mut shapes = Vec::new();
    for_each_free(lattice, n, |cells| shapes.push(cells.to_vec()));
    shapes
}

/// Module centers in metres for a shape: triangular axial (q, r) ↦ d·(q + r/2, r·√3/2); square (x, y) ↦ d·(x, y).
pub fn centers(lattice: Lattice, cells: &[(i32, i32)], d: f64) -> Vec<[f64; 2]> {
    cells
        .iter()
        .map(|&(a, b)| {
            let (a, b) = (a as f64, b as f64);
            match lattice {
                Lattice::Triangular => [d * (a + 0.5 * b), d * b * 3f64.sqrt() / 2.0],
                Lattice::Square => [d * a, d * b],
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::{HashSet, VecDeque};

    /// OEIS A000228 (free polyhexes), n = 1..=10.
    const POLYHEX: [usize; 10] = [1, 1, 3, 7, 22, 82, 333, 1448, 6572, 30490];
    /// OEIS A000105 (free polyominoes), n = 1..=10.
    const POLYOMINO: [usize; 10] = [1, 1, 2, 5, 12, 35, 108, 369, 1285, 4655];
    /// OEIS A001207 (fixed polyhexes), n = 1..=8.
    const FIXED_HEX: [usize; 8] = [1, 3, 11, 44, 186, 814, 3652, 16689];
    /// OEIS A001168 (fixed polyominoes), n = 1..=8.
    const FIXED_SQUARE: [usize; 8] = [1, 2, 6, 19, 63, 216, 760, 2725];

    const LATTICES: [Lattice; 2] = [Lattice::Triangular, Lattice::Square];

    fn count(lattice: Lattice, n: usize) -> usize {
        let mut k = 0;
        for_each_free(lattice, n, |_| k += 1);
        k
    }

    fn is_neighbour(lattice: Lattice, a: (i32, i32), b: (i32, i32)) -> bool {
        lattice.neighbours().contains(&(b.0 - a.0, b.1 - a.1))
    }

    /// Independent canonical form: minimum over images of the (r, q)-sorted, translated list.
    fn canonical(lattice: Lattice, cells: &[(i32, i32)]) -> Vec<(i32, i32)> {
        lattice
            .symmetries()
            .iter()
            .map(|&[a, b, c, d]| {
                let mut img: Vec<(i32, i32)> = cells
                    .iter()
                    .map(|&(q, r)| (c * q + d * r, a * q + b * r))
                    .collect();
                img.sort_unstable();
                let (r0, q0) = img[0];
                img.iter()
                    .map(|&(r, q)| (q - q0, r - r0))
                    .collect::<Vec<_>>()
            })
            .min_by_key(|v| v.iter().map(|&(q, r)| (r, q)).collect::<Vec<_>>())
            .unwrap()
    }

    #[test]
    fn polyhex_counts_match_oeis_a000228() {
        for (i, &want) in POLYHEX.iter().enumerate() {
            assert_eq!(count(Lattice::Triangular, i + 1), want, "n = {}", i + 1);
        }
    }

    #[test]
    fn polyomino_counts_match_oeis_a000105() {
        for (i, &want) in POLYOMINO.iter().enumerate() {
            assert_eq!(count(Lattice::Square, i + 1), want, "n = {}", i + 1);
        }
    }

    #[test]
    fn fixed_counts_match_oeis() {
        for (lattice, table) in [
            (Lattice::Triangular, FIXED_HEX),
            (Lattice::Square, FIXED_SQUARE),
        ] {
            for (i, &want) in table.iter().enumerate() {
                let mut k = 0;
                Walker::new(lattice, i + 1).run(&mut |_: &[i32], _: &[i32]| k += 1);
                assert_eq!(k, want, "{lattice:?} n = {}", i + 1);
            }
        }
    }

    #[test]
    fn zero_cells_gives_no_shapes() {
        for lattice in LATTICES {
            assert!(free_shapes(lattice, 0).is_empty());
        }
    }

    #[test]
    fn symmetries_are_the_lattice_point_group() {
        for (lattice, order) in [(Lattice::Triangular, 12), (Lattice::Square, 8)] {
            let syms = lattice.symmetries();
            assert_eq!(syms.len(), order);
            assert_eq!(syms[0], [1, 0, 0, 1]);
            assert_eq!(syms.iter().collect::<HashSet<_>>().len(), order);
            let nb: HashSet<_> = lattice.neighbours().iter().copied().collect();
            for &[a, b, c, d] in &syms {
                let img: HashSet<_> = nb
                    .iter()
                    .map(|&(q, r)| (a * q + b * r, c * q + d * r))
                    .collect();
                assert_eq!(img, nb, "{lattice:?} {:?}", [a, b, c, d]);
            }
        }
    }

    #[test]
    fn shapes_are_connected_with_distinct_cells_in_canonical_form() {
        for lattice in LATTICES {
            for n in 1..=8 {
                let shapes = free_shapes(lattice, n);
                for s in &shapes {
                    assert_eq!(s.len(), n);
                    assert_eq!(s[0], (0, 0));
                    let set: HashSet<_> = s.iter().copied().collect();
                    assert_eq!(set.len(), n, "{s:?}");
                    let mut reached = HashSet::from([s[0]]);
                    let mut queue = VecDeque::from([s[0]]);
                    while let Some(c) = queue.pop_front() {
                        for &(dq, dr) in lattice.neighbours() {
                            let nb = (c.0 + dq, c.1 + dr);
                            if set.contains(&nb) && reached.insert(nb) {
                                queue.push_back(nb);
                            }
                        }
                    }
                    assert_eq!(reached.len(), n, "disconnected {s:?}");
                    if n <= 6 {
                        assert_eq!(&canonical(lattice, s), s);
                    }
                }
            }
        }
    }

    #[test]
    fn no_two_shapes_are_equivalent() {
        for lattice in LATTICES {
            for n in 1..=6 {
                let shapes = free_shapes(lattice, n);
                let classes: HashSet<_> = shapes.iter().map(|s| canonical(lattice, s)).collect();
                assert_eq!(classes.len(), shapes.len(), "{lattice:?} n = {n}");
            }
        }
    }

    #[test]
    fn output_order_is_deterministic() {
        for lattice in LATTICES {
            assert_eq!(free_shapes(lattice, 7), free_shapes(lattice, 7));
        }
    }

    #[test]
    fn centers_are_d_apart_for_neighbours_and_no_closer_otherwise() {
        let d = 0.1;
        for lattice in LATTICES {
            for n in 1..=7 {
                for s in free_shapes(lattice, n) {
                    let p = centers(lattice, &s, d);
                    assert_eq!(p.len(), n);
                    for i in 0..n {
                        for j in i + 1..n {
                            let dist = (p[i][0] - p[j][0]).hypot(p[i][1] - p[j][1]);
                            if is_neighbour(lattice, s[i], s[j]) {
                                assert!((dist - d).abs() <= 1e-12, "{s:?} {i} {j} {dist}");
                            } else {
                                assert!(dist >= d - 1e-12, "{s:?} {i} {j} {dist}");
                            }
                        }
                    }
                }
            }
        }
    }

    #[test]
    fn triangular_centers_match_formation_axial_convention() {
        for s in free_shapes(Lattice::Triangular, 5) {
            for (p, &(q, r)) in centers(Lattice::Triangular, &s, 0.1).iter().zip(&s) {
                let want = crate::formation::families::axial_to_xy(q as i64, r as i64);
                assert!((p[0] - want[0]).abs() < 1e-15 && (p[1] - want[1]).abs() < 1e-15);
            }
        }
    }
}
