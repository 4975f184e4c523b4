//! A uniform grid hash over module centers for the validator's neighbour queries: overlaps and
//! docks inferred from contact distance in O(n) expected time instead of O(n²).
//!
//! Cells are squares of side d·(1 + DOCK_TOLERANCE), the largest center distance either query
//! looks for, so every pair they can report lies in the same or an adjacent cell. The answers are
//! exactly those of the all-pairs loops they replace: the same pairs, in the same order. Up to
//! [`ALL_PAIRS_MAX`] modules the grid is not built and every later module is a candidate (the
//! hash lookups cost more than the few pairs).

use std::collections::HashMap;

use super::{Module, DOCK_TOLERANCE};

/// Formations of at most this many modules test all pairs instead of building the grid.
const ALL_PAIRS_MAX: usize = 32;

/// Module indices by grid cell.
pub(super) struct Grid<'a> {
    modules: &'a [Module],
    cell: f64,
    /// The cells; None for at most [`ALL_PAIRS_MAX`] modules (every pair is a candidate).
    cells: Option<HashMap<(i64, i64), Vec<usize>>>,
}

impl<'a> Grid<'a> {
    /// The grid of `modules` for docked center distance `diameter` (metres).
    pub(super) fn new(modules: &'a [Module], diameter: f64) -> Grid<'a> {
        let cell = diameter * (1.0 + DOCK_TOLERANCE);
        let cells = (modules.len() > ALL_PAIRS_MAX).then(|| {
            let mut cells: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
            for (i, m) in modules.iter().enumerate() {
                cells.entry(key(m, cell)).or_default().push(i);
            }
            cells
        });
        Grid {
            modules,
            cell,
            cells,
        }
    }

    /// Indices j > i whose centers are within the cell size of module i (unordered candidates).
    fn candidates<'g>(
        &'g self,
        cells: &'g HashMap<(i64, i64), Vec<usize>>,
        i: usize,
    ) -> impl Iterator<Item = usize> + 'g {
        let (cx, cy) = key(&self.modules[i], self.cell);
        (-1..=1).flat_map(move |dx| {
            (-1..=1).flat_map(move |dy| {
                cells
                    .get(&(cx + dx, cy + dy))
                    .into_iter()
                    .flatten()
                    .copied()
                    .filter(move |&j| j > i)
            })
        })
    }

    /// The j > i, ascending, for which `close(i, j)` holds.
    pub(super) fn partners(&self, i: usize, close: impl Fn(usize, usize) -> bool) -> Vec<usize> {
        let Some(cells) = &self.cells else {
            return (i + 1..self.modules.len())
                .filter(|&j| close(i, j))
                .collect();
        };
        let mut js: Vec<usize> = self.candidates(cells, i).filter(|&j| close(i, j)).collect();
        js.sort_unstable();
        js
    }
}

fn key(m: &Module, cell: f64) -> (i64, i64) {
    ((m.x / cell).floor() as i64, (m.y / cell).floor() as i64)
}
