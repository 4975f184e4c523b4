//! Generated-family spec strings for `omniform sweep`: `ring:n=3..24`, `grid:2x3`,
//! `grid:rows=1..4,cols=1..6`, `hexdisc:radius=1..3`, `line:n=3..10`, `polyhex:n=3..10`,
//! `polyomino:n=3..10`.
//!
//! A parameter is an integer `k` or an inclusive range `a..b` (also `a..=b`). Parsing never
//! builds formations; [`Spec::expand`] does, in a deterministic order.

use std::fmt;
use std::ops::RangeInclusive;

use super::enumerate::{centers, for_each_free, Lattice};
use crate::formation::{families, Formation, FormationError, DEFAULT_MODULE_DIAMETER};

/// Largest n accepted for the exhaustive families (polyhex n = 12 already has 505,861 shapes).
pub const MAX_ANIMAL_N: usize = 12;
/// Largest n accepted for rings and lines.
pub const MAX_CHAIN_N: usize = 1000;
/// Largest hexdisc radius accepted.
pub const MAX_HEXDISC_RADIUS: usize = 20;
/// Largest grid side accepted.
pub const MAX_GRID_SIDE: usize = 100;

/// A parsed family spec.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Spec {
    /// Rings of n modules.
    Ring(RangeInclusive<usize>),
    /// Straight lines of n modules.
    Line(RangeInclusive<usize>),
    /// rows × cols grids (shapes with fewer than 3 modules are skipped).
    Grid {
        /// Row counts.
        rows: RangeInclusive<usize>,
        /// Column counts.
        cols: RangeInclusive<usize>,
    },
    /// Hexagonal discs of the given radii.
    Hexdisc(RangeInclusive<usize>),
    /// Every free polyhex of n modules.
    Polyhex(RangeInclusive<usize>),
    /// Every free polyomino of n modules.
    Polyomino(RangeInclusive<usize>),
}

/// Why a spec string is invalid.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct SpecError {
    /// The spec string as given.
    pub spec: String,
    /// What is wrong.
    pub message: String,
}

impl fmt::Display for SpecError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "bad family spec \"{}\": {} (examples: ring:n=3..24, grid:2x3, grid:rows=1..4,cols=1..6, \
             hexdisc:radius=1..3, line:n=3..10, polyhex:n=3..10, polyomino:n=3..10)",
            self.spec, self.message
        )
    }
}

impl std::error::Error for SpecError {}

/// The family names a spec may start with.
pub const FAMILIES: [&str; 6] = ["ring", "line", "grid", "hexdisc", "polyhex", "polyomino"];

/// True when `s` looks like a spec string (`word:...` with a letters-only word), so that a
/// command line can tell specs from file names before parsing.
pub fn looks_like_spec(s: &str) -> bool {
    match s.split_once(':') {
        Some((family, _)) => !family.is_empty() && family.chars().all(|c| c.is_ascii_alphabetic()),
        None => false,
    }
}

impl Spec {
    /// Parses a spec string.
    pub fn parse(s: &str) -> Result<Spec, SpecError> {
        let err = |m: String| SpecError {
            spec: s.to_string(),
            message: m,
        };
        let (family, rest) = s
            .split_once(':')
            .ok_or_else(|| err("expected FAMILY:PARAMS".into()))?;
        let params = parse_params(rest).map_err(err)?;
        let get = |key: &str, min: usize, max: usize| -> Result<RangeInclusive<usize>, SpecError> {
            let unknown: Vec<&str> = params
                .iter()
                .map(|(k, _)| k.as_str())
                .filter(|k| *k != key)
                .collect();
            if !unknown.is_empty() {
                return Err(err(format!(
                    "unknown parameter `{}` for {family} (expected `{key}`)",
                    unknown[0]
                )));
            }
            let (_, r) = params
                .iter()
                .find(|(k, _)| k == key)
                .ok_or_else(|| err(format!("missing parameter `{key}=`")))?;
            check_range(r, key, min, max).map_err(err)?;
            Ok(r.clone())
        };
        match family {
            "ring" => Ok(Spec::Ring(get("n", 3, MAX_CHAIN_N)?)),
            "line" => Ok(Spec::Line(get("n", 3, MAX_CHAIN_N)?)),
            "hexdisc" => Ok(Spec::Hexdisc(get("radius", 1, MAX_HEXDISC_RADIUS)?)),
            "polyhex" => Ok(Spec::Polyhex(get("n", 3, MAX_ANIMAL_N)?)),
            "polyomino" => Ok(Spec::Polyomino(get("n", 3, MAX_ANIMAL_N)?)),
            "grid" => {
                // `grid:2x3` shorthand.
                if let Some((a, b)) = rest.split_once('x') {
                    if !rest.contains('=') {
                        let rows = parse_value(a).map_err(err)?;
                        let cols = parse_value(b).map_err(err)?;
                        check_range(&rows, "rows", 1, MAX_GRID_SIDE).map_err(err)?;
                        check_range(&cols, "cols", 1, MAX_GRID_SIDE).map_err(err)?;
                        return grid_spec(rows, cols).map_err(err);
                    }
                }
                for (k, _) in &params {
                    if k != "rows" && k != "cols" {
                        return Err(err(format!(
                            "unknown parameter `{k}` for grid (expected `rows` and `cols`, or RxC)"
                        )));
                    }
                }
                let find = |key: &str| -> Result<RangeInclusive<usize>, SpecError> {
                    let (_, r) = params
                        .iter()
                        .find(|(k, _)| k == key)
                        .ok_or_else(|| err(format!("missing parameter `{key}=`")))?;
                    check_range(r, key, 1, MAX_GRID_SIDE).map_err(err)?;
                    Ok(r.clone())
                };
                grid_spec(find("rows")?, find("cols")?).map_err(err)
            }
            other => Err(err(format!(
                "unknown family `{other}` (expected one of {})",
                FAMILIES.join(", ")
            ))),
        }
    }

    /// Builds every formation of the spec, in a deterministic order, calling `visit` with each.
    ///
    /// Names: `ring-12`, `line-5`, `grid-2x3`, `hexdisc-2`, `polyhex-5-0007`, `polyomino-4-0003`
    /// (shape numbers start at 1, in enumeration order, zero-padded to 4 digits at least).
    pub fn expand(&self, mut visit: impl FnMut(Formation)) -> Result<(), FormationError> {
        match self {
            Spec::Ring(r) => r
                .clone()
                .try_for_each(|n| families::ring(n).map(&mut visit)),
            Spec::Line(r) => r
                .clone()
                .try_for_each(|n| families::line(n).map(&mut visit)),
            Spec::Hexdisc(r) => r
                .clone()
                .try_for_each(|k| families::hexdisc(k).map(&mut visit)),
            Spec::Grid { rows, cols } => {
                for a in rows.clone() {
                    for b in cols.clone() {
                        if a * b >= 3 {
                            visit(families::grid(a, b)?);
                        }
                    }
                }
                Ok(())
            }
            Spec::Polyhex(r) => animals(Lattice::Triangular, "polyhex", r.clone(), visit),
            Spec::Polyomino(r) => animals(Lattice::Square, "polyomino", r.clone(), visit),
        }
    }

    /// All formations of the spec (collects [`Spec::expand`]).
    pub fn formations(&self) -> Result<Vec<Formation>, FormationError> {
        let mut out = Vec::new();
        self.expand(|f| out.push(f))?;
        Ok(out)
    }
}

fn grid_spec(rows: RangeInclusive<usize>, cols: RangeInclusive<usize>) -> Result<Spec, String> {
    let any = rows.clone().any(|a| cols.clone().any(|b| a * b >= 3));
    if !any {
        return Err("every grid in this range has fewer than 3 modules".into());
    }
    Ok(Spec::Grid { rows, cols })
}

fn animals(
    lattice: Lattice,
    family: &str,
    ns: RangeInclusive<usize>,
    mut visit: impl FnMut(Formation),
) -> Result<(), FormationError> {
    for n in ns {
        let mut shapes = Vec::new();
        for_each_free(lattice, n, |cells| {
            shapes.push(centers(lattice, cells, DEFAULT_MODULE_DIAMETER))
        });
        let width = shapes.len().to_string().len().max(4);
        for (i, c) in shapes.iter().enumerate() {
            let name = format!("{family}-{n}-{:0width$}", i + 1);
            visit(Formation::from_centers(&name, c)?);
        }
    }
    Ok(())
}

fn check_range(r: &RangeInclusive<usize>, key: &str, min: usize, max: usize) -> Result<(), String> {
    if r.start() > r.end() {
        return Err(format!("`{key}` range {}..{} is empty", r.start(), r.end()));
    }
    if *r.start() < min || *r.end() > max {
        return Err(format!("`{key}` must be within {min}..{max}"));
    }
    Ok(())
}

fn parse_params(rest: &str) -> Result<Vec<(String, RangeInclusive<usize>)>, String> {
    let mut out: Vec<(String, RangeInclusive<usize>)> = Vec::new();
    if rest.trim().is_empty() {
        return Err("no parameters".into());
    }
    // `grid:2x3` has no `=`; it is handled by the caller.
    if !rest.contains('=') {
        return Ok(out);
    }
    for part in rest.split(',') {
        let (k, v) = part
            .split_once('=')
            .ok_or_else(|| format!("expected KEY=VALUE, found `{part}`"))?;
        let k = k.trim();
        if out.iter().any(|(key, _)| key == k) {
            return Err(format!("parameter `{k}` given twice"));
        }
        out.push((k.to_string(), parse_value(v)?));
    }
    Ok(out)
}

fn parse_value(v: &str) -> Result<RangeInclusive<usize>, String> {
    let v = v.trim();
    let num = |s: &str| -> Result<usize, String> {
        s.trim()
            .parse::<usize>()
            .map_err(|_| format!("`{s}` is not a non-negative integer"))
    };
    if let Some((a, b)) = v.split_once("..") {
        let b = b.strip_prefix('=').unwrap_or(b);
        Ok(num(a)?..=num(b)?)
    } else {
        let k = num(v)?;
        Ok(k..=k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_every_family() {
        assert_eq!(Spec::parse("ring:n=3..24").unwrap(), Spec::Ring(3..=24));
        assert_eq!(Spec::parse("ring:n=6").unwrap(), Spec::Ring(6..=6));
        assert_eq!(Spec::parse("line:n=3..=10").unwrap(), Spec::Line(3..=10));
        assert_eq!(
            Spec::parse("grid:2x3").unwrap(),
            Spec::Grid {
                rows: 2..=2,
                cols: 3..=3
            }
        );
        assert_eq!(
            Spec::parse("grid:rows=1..4,cols=1..6").unwrap(),
            Spec::Grid {
                rows: 1..=4,
                cols: 1..=6
            }
        );
        assert_eq!(
            Spec::parse("hexdisc:radius=1..3").unwrap(),
            Spec::Hexdisc(1..=3)
        );
        assert_eq!(
            Spec::parse("polyhex:n=3..10").unwrap(),
            Spec::Polyhex(3..=10)
        );
        assert_eq!(
            Spec::parse("polyomino:n=4").unwrap(),
            Spec::Polyomino(4..=4)
        );
    }

    #[test]
    fn rejects_bad_specs() {
        for bad in [
            "ring",
            "ring:",
            "ring:n=2..5",
            "ring:n=5..3",
            "ring:m=3",
            "ring:n=3,n=4",
            "ring:n=a",
            "ring:n=3,k=2",
            "wheel:n=3",
            "grid:1x2",
            "grid:rows=1..2",
            "grid:rows=1,cols=2",
            "grid:0x5",
            "hexdisc:radius=0",
            "polyhex:n=3..99",
            "polyomino:n=-1",
        ] {
            let e = Spec::parse(bad).expect_err(bad);
            assert!(e.to_string().contains(bad), "{e}");
        }
    }

    #[test]
    fn looks_like_spec_only_for_word_colon() {
        assert!(looks_like_spec("polyhex:n=3"));
        assert!(looks_like_spec("bogus:x"));
        assert!(!looks_like_spec("formations/a.json"));
        assert!(!looks_like_spec(":/x"));
        assert!(!looks_like_spec("./a:b"));
    }

    #[test]
    fn expands_in_order_with_counts_and_names() {
        let f = Spec::parse("polyhex:n=3..5").unwrap().formations().unwrap();
        assert_eq!(f.len(), 3 + 7 + 22);
        assert_eq!(f[0].name, "polyhex-3-0001");
        assert_eq!(f[3].name, "polyhex-4-0001");
        assert_eq!(f[31].name, "polyhex-5-0022");
        let f = Spec::parse("polyomino:n=3..4")
            .unwrap()
            .formations()
            .unwrap();
        assert_eq!(f.len(), 2 + 5);
        assert!(f.iter().all(|g| g.len() >= 3));
        let g = Spec::parse("grid:rows=1..2,cols=1..3")
            .unwrap()
            .formations()
            .unwrap();
        let names: Vec<&str> = g.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(names, ["grid-1x3", "grid-2x2", "grid-2x3"]);
        let h = Spec::parse("hexdisc:radius=1..2")
            .unwrap()
            .formations()
            .unwrap();
        assert_eq!(h.iter().map(|f| f.len()).collect::<Vec<_>>(), [7, 19]);
        let r = Spec::parse("ring:n=3..5").unwrap().formations().unwrap();
        assert_eq!(r.iter().map(|f| f.len()).collect::<Vec<_>>(), [3, 4, 5]);
    }
}
