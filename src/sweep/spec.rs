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
use crate::spec::{parse_range, split_name, ParamError, Params};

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
        let bad = |e: ParamError| err(e.to_string());
        let (family, Some(body)) = split_name(s) else {
            return Err(err("expected FAMILY:PARAMS".into()));
        };
        // One range-valued key per family (grid has two, or the RxC shorthand).
        let single = |key: &str, allowed: RangeInclusive<usize>| {
            let params = Params::parse(Some(body), &[key]).map_err(bad)?;
            params
                .range(key, allowed)
                .map_err(bad)?
                .ok_or_else(|| bad(ParamError::missing(key, &format!("{family}:{key}=a..b"))))
        };
        match family {
            "ring" => Ok(Spec::Ring(single("n", 3..=MAX_CHAIN_N)?)),
            "line" => Ok(Spec::Line(single("n", 3..=MAX_CHAIN_N)?)),
            "hexdisc" => Ok(Spec::Hexdisc(single("radius", 1..=MAX_HEXDISC_RADIUS)?)),
            "polyhex" => Ok(Spec::Polyhex(single("n", 3..=MAX_ANIMAL_N)?)),
            "polyomino" => Ok(Spec::Polyomino(single("n", 3..=MAX_ANIMAL_N)?)),
            "grid" => grid(body).map_err(bad),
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

    /// Calls `visit` with every shape of an exhaustive family (polyhex, polyomino) in
    /// [`Spec::expand`]'s order and with its names, without building the formations (a sweep
    /// builds them on its threads, and a shard only its own); false, visiting nothing, for the
    /// other families.
    pub fn expand_shapes(&self, visit: impl FnMut(Shape)) -> bool {
        match self {
            Spec::Polyhex(r) => shapes(Lattice::Triangular, "polyhex", r.clone(), visit),
            Spec::Polyomino(r) => shapes(Lattice::Square, "polyomino", r.clone(), visit),
            _ => return false,
        }
        true
    }

    /// All formations of the spec (collects [`Spec::expand`]).
    pub fn formations(&self) -> Result<Vec<Formation>, FormationError> {
        let mut out = Vec::new();
        self.expand(|f| out.push(f))?;
        Ok(out)
    }
}

/// `grid:RxC` or `grid:rows=a..b,cols=c..d`, at least one grid of 3 or more modules.
fn grid(body: &str) -> Result<Spec, ParamError> {
    let sides = 1..=MAX_GRID_SIDE;
    let (rows, cols) = match body.split_once('x') {
        Some((a, b)) if !body.contains('=') => (
            parse_range("rows", a, sides.clone())?,
            parse_range("cols", b, sides)?,
        ),
        _ => {
            let params = Params::parse(Some(body), &["rows", "cols"])?;
            let side = |key: &str| {
                params
                    .range(key, sides.clone())?
                    .ok_or_else(|| ParamError::missing(key, "grid:rows=a..b,cols=c..d or grid:RxC"))
            };
            (side("rows")?, side("cols")?)
        }
    };
    let any = rows.clone().any(|a| cols.clone().any(|b| a * b >= 3));
    if !any {
        return Err(ParamError::new(
            "",
            "every grid in this range has fewer than 3 modules",
        ));
    }
    Ok(Spec::Grid { rows, cols })
}

/// A generated shape before it is built into a formation.
#[derive(Debug, Clone, PartialEq)]
pub struct Shape {
    /// The formation's name, e.g. `polyhex-5-0007`.
    pub name: String,
    /// Module centres, metres (docked neighbours one module diameter apart).
    pub centers: Vec<[f64; 2]>,
}

impl Shape {
    /// The formation of the shape.
    pub fn formation(&self) -> Result<Formation, FormationError> {
        Formation::from_centers(&self.name, &self.centers)
    }
}

/// Visits every free animal of `ns` cells on `lattice` as a named [`Shape`], n by n.
fn shapes(lattice: Lattice, family: &str, ns: RangeInclusive<usize>, mut visit: impl FnMut(Shape)) {
    for n in ns {
        let mut all = Vec::new();
        for_each_free(lattice, n, |cells| {
            all.push(centers(lattice, cells, DEFAULT_MODULE_DIAMETER))
        });
        let width = all.len().to_string().len().max(4);
        for (i, centers) in all.into_iter().enumerate() {
            let name = format!("{family}-{n}-{:0width$}", i + 1);
            visit(Shape { name, centers });
        }
    }
}

/// Builds every free animal of `ns` cells on `lattice` (see [`shapes`]).
fn animals(
    lattice: Lattice,
    family: &str,
    ns: RangeInclusive<usize>,
    mut visit: impl FnMut(Formation),
) -> Result<(), FormationError> {
    let mut result = Ok(());
    shapes(lattice, family, ns, |s| {
        if result.is_ok() {
            result = s.formation().map(&mut visit);
        }
    });
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_build_the_formations_expand_gives_in_the_same_order() {
        for spec in ["polyhex:n=3..6", "polyomino:n=3..5"] {
            let spec = Spec::parse(spec).unwrap();
            let mut shapes = Vec::new();
            assert!(spec.expand_shapes(|s| shapes.push(s)));
            let formations = spec.formations().unwrap();
            assert_eq!(shapes.len(), formations.len());
            for (s, f) in shapes.iter().zip(&formations) {
                let built = s.formation().unwrap();
                assert_eq!(built.name, f.name);
                assert_eq!(built.positions(), f.positions(), "{}", f.name);
                assert_eq!(built.docks, f.docks, "{}", f.name);
            }
        }
        assert!(!Spec::parse("ring:n=3..5").unwrap().expand_shapes(|_| {}));
    }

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
