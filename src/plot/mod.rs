//! Drawing formations and results (SVG and PNG).
//!
//! [`draw_formation`] draws every module's 24-gon contour to scale (face-to-face diameter d),
//! its id, the dock edges, the wheel headings as double-headed lines (an axis: θ ≡ θ + π), the structure origin with short x/y
//! axes, and a caption with the optimization numbers. Axes are in metres with equal scale.
//! Text uses the DejaVu Sans font bundled by the `dejavu` crate, registered once on first use.
//! Files are written atomically (temporary file beside the target, then rename).

pub(crate) mod drawing;
pub mod series;
pub mod simulation;

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::formation::Formation;

/// Numbers printed in the caption of a formation drawing.
#[derive(Debug, Clone, Default)]
pub struct Caption {
    /// Objective f(θ) = cond(M) + σ_max(M)².
    pub objective: Option<f64>,
    /// Condition number cond(M) (dimensionless).
    pub cond: Option<f64>,
    /// Largest singular value σ_max(M), 1/m.
    pub sigma_max: Option<f64>,
    /// Gap f − LB to the certified lower bound.
    pub gap: Option<f64>,
    /// Further caption lines, printed as given.
    pub extra: Vec<String>,
}

/// Why a figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
pub enum PlotError {
    /// The output file name does not end in `.svg` or `.png`.
    #[error("{}: unsupported figure format (the file name must end in .svg or .png)", path.display())]
    UnsupportedExtension {
        /// The requested output path.
        path: PathBuf,
    },
    /// The formation cannot be drawn (no modules, non-finite coordinates, bad dock indices, ...).
    #[error("cannot draw formation: {0}")]
    InvalidFormation(String),
    /// The plotting library failed (font, backend or encoder error).
    #[error("drawing failed: {0}")]
    Draw(String),
    /// The figure could not be written.
    #[error("{}: cannot write figure", path.display())]
    Io {
        /// The output path.
        path: PathBuf,
        /// Underlying I/O error.
        #[source]
        source: std::io::Error,
    },
}

/// Output formats chosen by file extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Format {
    Svg,
    Png,
}

fn format_of(path: &Path) -> Result<Format, PlotError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase());
    match ext.as_deref() {
        Some("svg") => Ok(Format::Svg),
        Some("png") => Ok(Format::Png),
        _ => Err(PlotError::UnsupportedExtension {
            path: path.to_path_buf(),
        }),
    }
}

/// Registers the bundled DejaVu Sans font as "sans-serif" (normal and bold), once per process.
/// (On wasm32 plotters measures text with the browser's fonts: nothing to register.)
#[cfg(target_arch = "wasm32")]
pub(crate) fn ensure_font() -> Result<(), PlotError> {
    Ok(())
}

/// Registers the bundled DejaVu Sans font as "sans-serif" (normal and bold), once per process.
#[cfg(not(target_arch = "wasm32"))]
pub(crate) fn ensure_font() -> Result<(), PlotError> {
    use plotters::style::FontStyle;
    use std::sync::OnceLock;
    static FONT: OnceLock<Result<(), String>> = OnceLock::new();
    FONT.get_or_init(|| {
        plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular())
            .map_err(|_| "the bundled DejaVu Sans font is invalid".to_string())?;
        plotters::style::register_font("sans-serif", FontStyle::Bold, dejavu::sans::bold())
            .map_err(|_| "the bundled DejaVu Sans Bold font is invalid".to_string())?;
        Ok(())
    })
    .clone()
    .map_err(PlotError::Draw)
}

/// A figure that renders on any plotters backend (formation drawings, sweep figures).
pub(crate) trait Render {
    /// Figure size in pixels.
    fn size(&self) -> (u32, u32);
    /// Draws the whole figure onto `root`.
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError>;
}

impl Render for drawing::Figure {
    fn size(&self) -> (u32, u32) {
        drawing::Figure::size(self)
    }
    fn render<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), PlotError> {
        drawing::Figure::render(self, root)
    }
}

/// Draws a formation (or result) to `path`; format by extension: .svg or .png (else error).
pub fn draw_formation(
    formation: &Formation,
    caption: &Caption,
    path: &Path,
) -> Result<(), PlotError> {
    format_of(path)?;
    ensure_font()?;
    save(&drawing::Figure::new(formation, caption)?, path)
}

/// Renders a formation drawing to an SVG string (used by draw_formation and tests).
pub fn formation_svg(formation: &Formation, caption: &Caption) -> Result<String, PlotError> {
    ensure_font()?;
    svg_string(&drawing::Figure::new(formation, caption)?)
}

/// Renders `figure` to an SVG string.
pub(crate) fn svg_string(figure: &impl Render) -> Result<String, PlotError> {
    ensure_font()?;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, figure.size()).into_drawing_area();
        figure.render(&root)?;
        root.present().map_err(drawing::draw_err)?;
    }
    // The PNGs use the bundled DejaVu Sans; name it first so an SVG viewer that has it (most
    // do) shows the same glyphs, and falls back to its sans-serif otherwise.
    Ok(svg.replace(
        "font-family=\"sans-serif\"",
        &format!("font-family=\"{SVG_FONT_FAMILY}\""),
    ))
}

/// The font family every SVG text asks for: the bundled font first.
pub const SVG_FONT_FAMILY: &str = "DejaVu Sans, Verdana, sans-serif";

/// Writes `figure` to `path` (.svg or .png by extension), atomically: SVG through
/// [`crate::io::write_atomic`]; PNG rendered beside `path` and renamed into place, since plotters
/// encodes PNG only to a file (through the `image` crate, choosing the format by the file's
/// extension, so the temporary file ends in `.png`).
pub(crate) fn save(figure: &impl Render, path: &Path) -> Result<(), PlotError> {
    let io_err = |source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    };
    match format_of(path)? {
        Format::Svg => {
            crate::io::write_atomic(path, svg_string(figure)?.as_bytes()).map_err(io_err)
        }
        Format::Png => save_png(figure, path),
    }
}

/// PNG files are not written in the browser build (wasm32 has no file-backed bitmap): draw SVG.
#[cfg(target_arch = "wasm32")]
fn save_png(_figure: &impl Render, path: &Path) -> Result<(), PlotError> {
    Err(PlotError::Draw(format!(
        "{}: PNG files are not written in the browser build (use .svg)",
        path.display()
    )))
}

/// Writes `figure` as PNG to `path`: rendered beside it, then renamed into place.
#[cfg(not(target_arch = "wasm32"))]
fn save_png(figure: &impl Render, path: &Path) -> Result<(), PlotError> {
    use std::sync::atomic::{AtomicUsize, Ordering};
    static COUNTER: AtomicUsize = AtomicUsize::new(0);
    let io_err = |source| PlotError::Io {
        path: path.to_path_buf(),
        source,
    };
    ensure_font()?;
    let mut tmp = crate::io::temp_path(path).into_os_string();
    tmp.push(format!(".{}.png", COUNTER.fetch_add(1, Ordering::Relaxed)));
    let tmp = PathBuf::from(tmp);
    let drawn = (|| {
        let root = BitMapBackend::new(&tmp, figure.size()).into_drawing_area();
        figure.render(&root)?;
        root.present().map_err(drawing::draw_err)
    })();
    let result = drawn.and_then(|()| std::fs::rename(&tmp, path).map_err(io_err));
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::formation::families;
    use std::f64::consts::PI;

    fn test_dir(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("omniform-plot-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    fn sample_caption() -> Caption {
        Caption {
            objective: Some(22963.47),
            cond: Some(1.633),
            sigma_max: Some(151.53),
            gap: Some(0.012),
            extra: vec!["seed 7, 64 starts".to_string()],
        }
    }

    fn grid_with_headings() -> Formation {
        families::grid(2, 3)
            .unwrap()
            .with_headings(&[0.0, PI / 2.0, PI / 4.0, 1.0, 2.0, 3.0])
    }

    /// Contents of every `<text>` element, trimmed.
    fn texts(svg: &str) -> Vec<String> {
        svg.split("<text")
            .skip(1)
            .filter_map(|t| {
                let body = &t[t.find('>')? + 1..];
                Some(body[..body.find("</text>")?].trim().to_string())
            })
            .collect()
    }

    fn arrow_colour() -> String {
        let (r, g, b) = drawing::ARROW.rgb();
        format!("#{r:02X}{g:02X}{b:02X}")
    }

    #[test]
    fn svg_has_name_ids_contours_and_caption() {
        let f = grid_with_headings();
        let svg = formation_svg(&f, &sample_caption()).unwrap();
        assert!(svg.starts_with("<svg"), "not an SVG document");
        assert!(svg.trim_end().ends_with("</svg>"), "SVG not closed");
        let t = texts(&svg);
        assert!(t.contains(&f.name), "title in {t:?}");
        for m in &f.modules {
            assert!(t.contains(&m.id), "id {} in {t:?}", m.id);
        }
        let polygons = svg.matches("<polygon").count();
        assert!(
            polygons >= f.len(),
            "{polygons} polygons for {} modules",
            f.len()
        );
        assert!(t.iter().any(|s| s == "x (m)") && t.iter().any(|s| s == "y (m)"));
        assert!(
            t.iter().any(|s| s == "x") && t.iter().any(|s| s == "y"),
            "origin axes"
        );
        assert!(svg.contains("22963.4700"), "objective in caption");
        assert!(
            svg.contains("151.5300 1/m") && svg.contains("0.0120"),
            "one precision"
        );
        assert!(svg.contains("seed 7, 64 starts"), "extra caption line");
        assert!(svg.contains(&arrow_colour()), "heading arrows drawn");
    }

    #[test]
    fn without_headings_draws_no_arrows() {
        let f = families::ring(6).unwrap();
        let svg = formation_svg(&f, &Caption::default()).unwrap();
        let t = texts(&svg);
        for m in &f.modules {
            assert!(t.contains(&m.id), "id {} in {t:?}", m.id);
        }
        assert!(t.contains(&f.name));
        assert!(!svg.contains(&arrow_colour()), "arrows without headings");
        assert!(!svg.contains("objective"), "empty caption printed numbers");
    }

    #[test]
    fn png_is_written_atomically() {
        let dir = test_dir("png");
        let p = dir.join("grid.png");
        draw_formation(&grid_with_headings(), &sample_caption(), &p).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert!(bytes.len() > 1000, "PNG of {} bytes", bytes.len());
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG magic");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names, vec![std::ffi::OsString::from("grid.png")]);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn svg_file_is_written() {
        let dir = test_dir("svg");
        let p = dir.join("ring.SVG");
        draw_formation(&families::ring(6).unwrap(), &Caption::default(), &p).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.starts_with("<svg") && texts(&text).contains(&"ring-6".to_string()));
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unsupported_extension_writes_nothing() {
        let dir = test_dir("pdf");
        for name in ["grid.pdf", "grid", "grid.svg.bak"] {
            let p = dir.join(name);
            let err = draw_formation(&grid_with_headings(), &Caption::default(), &p).unwrap_err();
            assert!(
                matches!(err, PlotError::UnsupportedExtension { .. }),
                "{name}: {err}"
            );
            assert!(err.to_string().contains(name), "{err}");
        }
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0, "files written");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn missing_directory_is_an_io_error() {
        let dir = test_dir("nodir");
        let p = dir.join("absent").join("f.png");
        let err = draw_formation(&grid_with_headings(), &Caption::default(), &p).unwrap_err();
        assert!(
            matches!(err, PlotError::Io { .. } | PlotError::Draw(_)),
            "{err}"
        );
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn bad_input_is_an_error_not_a_panic() {
        let mut f = grid_with_headings();
        f.modules[2].x = f64::NAN;
        assert!(matches!(
            formation_svg(&f, &Caption::default()),
            Err(PlotError::InvalidFormation(_))
        ));
        let mut f = grid_with_headings();
        f.docks.push((0, 99));
        assert!(matches!(
            formation_svg(&f, &Caption::default()),
            Err(PlotError::InvalidFormation(_))
        ));
        let mut f = grid_with_headings();
        f.modules.clear();
        f.docks.clear();
        assert!(formation_svg(&f, &Caption::default()).is_err());
        let mut f = grid_with_headings();
        f.module_diameter = 0.0;
        assert!(formation_svg(&f, &Caption::default()).is_err());
        // A non-finite heading or caption number is skipped or printed, never a panic.
        let mut f = grid_with_headings();
        f.modules[0].heading = Some(f64::INFINITY);
        let c = Caption {
            cond: Some(f64::INFINITY),
            ..Caption::default()
        };
        let svg = formation_svg(&f, &c).unwrap();
        assert!(svg.contains("cond(M) = ∞"));
    }
}
