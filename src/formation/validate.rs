//! Validation of a parsed formation file: defaults, module placement (coordinates or a face of an
//! earlier module), overlaps, docks (declared or inferred from contact) and connectivity. Every
//! error names the file and the field.

use crate::math;
use std::collections::{HashMap, HashSet};

use super::file::{FormationFile, ModuleEntry, SCHEMA_VERSION};
use super::grid::Grid;
use super::ranges;
use super::{
    field_err, Formation, FormationError, Module, DEFAULT_MODULE_DIAMETER, DEFAULT_WHEEL_RADIUS,
    DOCK_TOLERANCE, FACES,
};

impl Formation {
    /// Validates an already-parsed file model; `file` names the source in errors, `stem` is the
    /// default name.
    pub fn from_file_model(
        raw: FormationFile,
        file: &str,
        stem: &str,
    ) -> Result<Formation, FormationError> {
        check_schema_version(raw.schema_version, file)?;
        let wheel_radius = ranges::length_in_range(
            file,
            "wheel_radius",
            raw.wheel_radius,
            DEFAULT_WHEEL_RADIUS,
            ranges::WHEEL_RADIUS_RANGE,
        )?;
        let module_diameter = ranges::length_in_range(
            file,
            "module_diameter",
            raw.module_diameter,
            DEFAULT_MODULE_DIAMETER,
            ranges::MODULE_DIAMETER_RANGE,
        )?;
        ranges::check_wheel_fits(file, wheel_radius, module_diameter)?;
        check_origin(raw.origin, file)?;
        let n = raw.modules.len();
        if n < 3 {
            return Err(field_err(
                file,
                "modules",
                format!("a structure needs at least 3 modules, found {n}"),
            ));
        }
        let placed = place_modules(&raw.modules, module_diameter, file)?;
        ranges::check_coordinates(file, &placed.modules, module_diameter)?;
        check_overlaps(&placed.modules, module_diameter, file)?;
        let docks_declared = raw.docks.is_some();
        let docks = match &raw.docks {
            Some(list) => declared_docks(list, &placed, module_diameter, file)?,
            None => infer_docks(&placed.modules, module_diameter),
        };
        let modules = placed.modules;
        if let Some(unreached) = first_unconnected(n, &docks) {
            let how = if docks_declared {
                "declared"
            } else {
                "inferred from contact distance"
            };
            return Err(field_err(
                file,
                "docks",
                format!(
                    "the docking graph ({how}) is not connected: \"{}\" cannot be reached from \"{}\"{}",
                    modules[unreached].id,
                    modules[0].id,
                    millimetre_hint(&modules, module_diameter)
                ),
            ));
        }
        let name = raw.name.unwrap_or_else(|| stem.to_string());
        let formation = Formation {
            name,
            wheel_radius,
            module_diameter,
            origin: raw.origin,
            modules,
            docks,
            docks_declared,
            optimization: raw.optimization,
            energy_check: raw.energy_check,
        };
        if let Some(origin) = formation.origin {
            let centroid = super::centroid(&formation.modules);
            ranges::check_origin_distance(
                file,
                origin,
                centroid,
                &formation.modules,
                module_diameter,
            )?;
        }
        Ok(formation)
    }
}

/// The modules with their ids and centers resolved, and the docks implied by `attach`.
struct Placed {
    modules: Vec<Module>,
    /// Module index by id.
    index: HashMap<String, usize>,
    /// (earlier, later) index pairs placed by `attach` (i < j).
    attach_docks: Vec<(usize, usize)>,
}

fn check_schema_version(version: Option<u64>, file: &str) -> Result<(), FormationError> {
    match version {
        Some(v) if v != SCHEMA_VERSION => Err(field_err(
            file,
            "schema_version",
            format!("version {v} is not supported (this omniform reads version {SCHEMA_VERSION})"),
        )),
        _ => Ok(()),
    }
}

fn check_origin(origin: Option<[f64; 2]>, file: &str) -> Result<(), FormationError> {
    if let Some(o) = origin {
        for (k, v) in o.iter().enumerate() {
            if !v.is_finite() {
                return Err(field_err(
                    file,
                    format!("origin[{k}]"),
                    "must be a finite number (metres)",
                ));
            }
        }
    }
    Ok(())
}

/// Ids and centers in file order; `attach` refers to earlier modules only.
fn place_modules(
    entries: &[ModuleEntry],
    diameter: f64,
    file: &str,
) -> Result<Placed, FormationError> {
    let n = entries.len();
    let mut placed = Placed {
        modules: Vec::with_capacity(n),
        index: HashMap::with_capacity(n),
        attach_docks: Vec::new(),
    };
    for (i, m) in entries.iter().enumerate() {
        let id = m.id.clone().unwrap_or_else(|| i.to_string());
        if id.is_empty() {
            return Err(field_err(
                file,
                format!("modules[{i}].id"),
                "must not be empty",
            ));
        }
        if let Some(&j) = placed.index.get(&id) {
            return Err(field_err(
                file,
                format!("modules[{i}].id"),
                format!("duplicate id \"{id}\" (already used by modules[{j}])"),
            ));
        }
        let (x, y) = module_center(i, m, &mut placed, diameter, file)?;
        let heading = match m.heading {
            Some(h) => Some(finite(file, &format!("modules[{i}].heading"), h)?),
            None => None,
        };
        placed.index.insert(id.clone(), i);
        placed.modules.push(Module { id, x, y, heading });
    }
    Ok(placed)
}

/// Module i's center (m): its `x`, `y`, or the face of an earlier module it attaches to (which
/// records the dock).
fn module_center(
    i: usize,
    m: &ModuleEntry,
    placed: &mut Placed,
    diameter: f64,
    file: &str,
) -> Result<(f64, f64), FormationError> {
    match (&m.attach, m.x, m.y) {
        (Some(a), None, None) => {
            let Some(&j) = placed.index.get(&a.to) else {
                return Err(field_err(
                    file,
                    format!("modules[{i}].attach.to"),
                    format!("\"{}\" is not the id of an earlier module", a.to),
                ));
            };
            if !(0..FACES).contains(&a.face) {
                return Err(field_err(
                    file,
                    format!("modules[{i}].attach.face"),
                    format!("face {} is out of range 0..=23 (faces every 15°)", a.face),
                ));
            }
            let to = &placed.modules[j];
            let (x, y) = face_position(to.x, to.y, a.face, diameter);
            placed.attach_docks.push((j.min(i), j.max(i)));
            Ok((x, y))
        }
        (Some(_), _, _) => Err(field_err(
            file,
            format!("modules[{i}]"),
            "give either `x` and `y` or `attach`, not both",
        )),
        (None, Some(x), Some(y)) => Ok((
            finite(file, &format!("modules[{i}].x"), x)?,
            finite(file, &format!("modules[{i}].y"), y)?,
        )),
        (None, None, _) => Err(field_err(
            file,
            format!("modules[{i}].x"),
            "missing: give `x` and `y` in metres, or `attach`",
        )),
        (None, _, None) => Err(field_err(
            file,
            format!("modules[{i}].y"),
            "missing: give `x` and `y` in metres, or `attach`",
        )),
    }
}

/// Overlap: any two centers closer than d − tol; the error names the first such pair (i, j) in
/// lexicographic order. Neighbours come from a grid hash ([`super::grid`]).
fn check_overlaps(modules: &[Module], diameter: f64, file: &str) -> Result<(), FormationError> {
    let tol = DOCK_TOLERANCE * diameter;
    let grid = Grid::new(modules, diameter);
    let overlaps = |i: usize, j: usize| distance(&modules[i], &modules[j]) < diameter - tol;
    for i in 0..modules.len() {
        if let Some(&j) = grid.partners(i, overlaps).first() {
            let dist = distance(&modules[i], &modules[j]);
            return Err(field_err(
                file,
                format!("modules[{j}]"),
                format!(
                    "\"{}\" overlaps \"{}\": centers {:.4} m apart, less than the module diameter {:.4} m",
                    modules[j].id, modules[i].id, dist, diameter
                ),
            ));
        }
    }
    Ok(())
}

/// The declared docks, each checked (known ids, not a self-dock, at contact distance, not
/// repeated), then the docks implied by `attach` that were not declared.
fn declared_docks(
    list: &[[String; 2]],
    placed: &Placed,
    diameter: f64,
    file: &str,
) -> Result<Vec<(usize, usize)>, FormationError> {
    let (modules, index) = (&placed.modules, &placed.index);
    let tol = DOCK_TOLERANCE * diameter;
    let mut docks: Vec<(usize, usize)> = Vec::new();
    let mut seen: HashSet<(usize, usize)> = HashSet::with_capacity(list.len());
    for (k, [a, b]) in list.iter().enumerate() {
        let lookup = |name: &String, side: usize| {
            index.get(name).copied().ok_or_else(|| {
                field_err(
                    file,
                    format!("docks[{k}][{side}]"),
                    format!("\"{name}\" is not a module id"),
                )
            })
        };
        let i = lookup(a, 0)?;
        let j = lookup(b, 1)?;
        if i == j {
            return Err(field_err(
                file,
                format!("docks[{k}]"),
                format!("docks \"{a}\" to itself"),
            ));
        }
        let dist = distance(&modules[i], &modules[j]);
        if (dist - diameter).abs() > tol {
            return Err(field_err(
                file,
                format!("docks[{k}]"),
                format!(
                    "\"{a}\" and \"{b}\" are {dist:.4} m apart; docked modules are {diameter:.4} m ± {tol:.4} m apart"
                ),
            ));
        }
        let pair = (i.min(j), i.max(j));
        if !seen.insert(pair) {
            return Err(field_err(
                file,
                format!("docks[{k}]"),
                format!("\"{a}\"–\"{b}\" is declared twice"),
            ));
        }
        docks.push(pair);
    }
    for &p in &placed.attach_docks {
        if seen.insert(p) {
            docks.push(p);
        }
    }
    Ok(docks)
}

fn finite(file: &str, field: &str, v: f64) -> Result<f64, FormationError> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(field_err(
            file,
            field,
            format!("must be a finite number, got {v}"),
        ))
    }
}

fn distance(a: &Module, b: &Module) -> f64 {
    math::hypot(a.x - b.x, a.y - b.y)
}

/// Center of a module docked on face `face` (every 15° CCW from +x) of a module at (x, y), metres.
pub fn face_position(x: f64, y: f64, face: i64, diameter: f64) -> (f64, f64) {
    let a = (face.rem_euclid(FACES) as f64) * std::f64::consts::PI / 12.0;
    (x + diameter * math::cos(a), y + diameter * math::sin(a))
}

/// Docks inferred from contact: pairs (i < j, in lexicographic order) whose centers are d apart
/// within the dock tolerance. Neighbours come from a grid hash, O(n) expected.
pub fn infer_docks(modules: &[Module], diameter: f64) -> Vec<(usize, usize)> {
    let tol = DOCK_TOLERANCE * diameter;
    let grid = Grid::new(modules, diameter);
    let touch = |i: usize, j: usize| (distance(&modules[i], &modules[j]) - diameter).abs() <= tol;
    let mut docks = Vec::new();
    for i in 0..modules.len() {
        docks.extend(grid.partners(i, touch).into_iter().map(|j| (i, j)));
    }
    docks
}

/// The all-pairs O(n²) dock inference [`infer_docks`] replaces, kept as its reference in tests.
pub fn infer_docks_brute_force(modules: &[Module], diameter: f64) -> Vec<(usize, usize)> {
    let tol = DOCK_TOLERANCE * diameter;
    let mut docks = Vec::new();
    for i in 0..modules.len() {
        for j in i + 1..modules.len() {
            if (distance(&modules[i], &modules[j]) - diameter).abs() <= tol {
                docks.push((i, j));
            }
        }
    }
    docks
}

/// Modules whose nearest neighbours all lie this many module diameters away (±10 %) look like a
/// file written in millimetres.
const MILLIMETRE_RATIO: f64 = 1000.0;

/// How many modules the millimetre hint looks at (each against all): enough to be sure, cheap for
/// 100,000 modules.
const MILLIMETRE_SAMPLE: usize = 64;

/// A hint for a disconnected formation whose nearest-neighbour distances are all about 1000
/// module diameters (the file is probably in millimetres), or an empty string.
fn millimetre_hint(modules: &[Module], diameter: f64) -> String {
    let nearest = |i: usize| {
        let a = &modules[i];
        modules
            .iter()
            .enumerate()
            .filter(|&(j, _)| j != i)
            .map(|(_, b)| math::hypot(a.x - b.x, a.y - b.y))
            .fold(f64::INFINITY, f64::min)
    };
    let near_mm = |i: usize| {
        let ratio = nearest(i) / (MILLIMETRE_RATIO * diameter);
        (0.9..=1.1).contains(&ratio)
    };
    if (0..modules.len().min(MILLIMETRE_SAMPLE)).all(near_mm) {
        format!(
            "; every module's nearest neighbour is about {MILLIMETRE_RATIO} module diameters \
             ({} m) away: the coordinates look like millimetres, but formation files are in metres",
            MILLIMETRE_RATIO * diameter
        )
    } else {
        String::new()
    }
}

/// First module index not reachable from module 0 through `docks`, if any.
fn first_unconnected(n: usize, docks: &[(usize, usize)]) -> Option<usize> {
    let mut adj = vec![Vec::new(); n];
    for &(i, j) in docks {
        adj[i].push(j);
        adj[j].push(i);
    }
    let mut seen = vec![false; n];
    let mut stack = vec![0];
    seen[0] = true;
    while let Some(i) = stack.pop() {
        for &j in &adj[i] {
            if !seen[j] {
                seen[j] = true;
                stack.push(j);
            }
        }
    }
    seen.iter().position(|s| !s)
}
