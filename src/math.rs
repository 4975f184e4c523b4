//! The elementary functions (sin, cos, atan2, hypot, exp, …) every result of the crate is computed
//! with: one implementation on every target, so a result file, a simulation report or an export
//! is the same bytes natively and in the browser.
//!
//! `f64::sin` and its siblings call the platform's math library: glibc natively, a portable Rust
//! libm on `wasm32-unknown-unknown`. Both are accurate to about an ulp, but not the same ulp, so
//! the same inputs gave results that differed in their last digits between the CLI and the page.
//! These functions call the rust-lang `libm` crate (pure Rust, the code wasm's standard library
//! is built from) on every target instead. `sqrt`, `abs`, `floor`, `%`, `mul_add` and the other
//! correctly rounded or exact operations are the same everywhere and stay the standard library's.
//!
//! The optimizer's hot path has its own portable polynomial ([`crate::objective::sin_cos`]); the
//! drawings of [`crate::plot`] and the interval arithmetic of the certificate keep the standard
//! library (neither feeds a result file). A test below keeps the rest of the library on this
//! module.

pub(crate) mod pair;

/// sin x (x in rad).
#[inline]
pub fn sin(x: f64) -> f64 {
    libm::sin(x)
}

/// cos x (x in rad).
#[inline]
pub fn cos(x: f64) -> f64 {
    libm::cos(x)
}

/// (sin x, cos x) (x in rad) with one argument reduction, the same values as [`sin`] and [`cos`].
#[inline]
pub fn sin_cos(x: f64) -> (f64, f64) {
    libm::sincos(x)
}

/// tan x (x in rad).
#[inline]
pub fn tan(x: f64) -> f64 {
    libm::tan(x)
}

/// The angle (rad, in [−π, π]) of the point (x, y): atan2(y, x).
#[inline]
pub fn atan2(y: f64, x: f64) -> f64 {
    libm::atan2(y, x)
}

/// atan x (rad, in [−π/2, π/2]).
#[inline]
pub fn atan(x: f64) -> f64 {
    libm::atan(x)
}

/// asin x (rad, in [−π/2, π/2]; NaN outside [−1, 1]).
#[inline]
pub fn asin(x: f64) -> f64 {
    libm::asin(x)
}

/// acos x (rad, in [0, π]; NaN outside [−1, 1]).
#[inline]
pub fn acos(x: f64) -> f64 {
    libm::acos(x)
}

/// √(x² + y²) without undue overflow or underflow.
#[inline]
pub fn hypot(x: f64, y: f64) -> f64 {
    libm::hypot(x, y)
}

/// eˣ.
#[inline]
pub fn exp(x: f64) -> f64 {
    libm::exp(x)
}

/// The natural logarithm ln x.
#[inline]
pub fn ln(x: f64) -> f64 {
    libm::log(x)
}

/// The decimal logarithm log₁₀ x.
#[inline]
pub fn log10(x: f64) -> f64 {
    libm::log10(x)
}

/// xʸ.
#[inline]
pub fn powf(x: f64, y: f64) -> f64 {
    libm::pow(x, y)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_the_standard_library_to_an_ulp_or_two() {
        let close = |a: f64, b: f64| (a - b).abs() <= 4.0 * f64::EPSILON * a.abs().max(b.abs());
        for k in -2000i32..=2000 {
            let x = k as f64 * 0.0123;
            assert!(
                close(sin(x), x.sin()) || (sin(x) - x.sin()).abs() < 1e-15,
                "sin {x}"
            );
            assert!(
                close(cos(x), x.cos()) || (cos(x) - x.cos()).abs() < 1e-15,
                "cos {x}"
            );
            assert_eq!(sin_cos(x), (sin(x), cos(x)));
            assert!(close(atan2(x, 1.5), x.atan2(1.5)), "atan2 {x}");
            assert!(close(hypot(x, 0.7), x.hypot(0.7)), "hypot {x}");
            assert!(close(atan(x), x.atan()) || x == 0.0, "atan {x}");
            let e = x / 100.0;
            assert!(close(exp(e), e.exp()), "exp {e}");
            let u = (k as f64 / 2000.0).clamp(-1.0, 1.0);
            assert!(close(acos(u), u.acos()), "acos {u}");
            assert!(close(asin(u), u.asin()) || u == 0.0, "asin {u}");
            let p = 1.0 + k.abs() as f64;
            assert!(
                close(ln(p), p.ln()) && close(log10(p), p.log10()),
                "log {p}"
            );
            assert!(close(powf(p, 0.37), p.powf(0.37)), "powf {p}");
            assert!(close(tan(e), e.tan()) || e == 0.0, "tan {e}");
        }
    }

    #[test]
    fn exact_values() {
        assert_eq!(sin(0.0), 0.0);
        assert_eq!(cos(0.0), 1.0);
        assert_eq!(atan2(0.0, -1.0), std::f64::consts::PI);
        assert_eq!(atan2(1.0, 0.0), std::f64::consts::FRAC_PI_2);
        assert_eq!(hypot(3.0, 4.0), 5.0);
        assert_eq!(exp(0.0), 1.0);
        assert_eq!(ln(1.0), 0.0);
        assert_eq!(log10(1000.0), 3.0);
        assert_eq!(powf(2.0, 10.0), 1024.0);
        assert_eq!(acos(1.0), 0.0);
        assert!(acos(1.5).is_nan());
    }

    /// The platform's functions that round differently on another target.
    const PLATFORM: [&str; 13] = [
        ".sin()",
        ".cos()",
        ".sin_cos()",
        ".tan()",
        ".atan2(",
        ".atan()",
        ".asin()",
        ".acos()",
        ".hypot(",
        ".exp()",
        ".ln()",
        ".log10()",
        ".powf(",
    ];

    /// Files allowed to call them: drawings, the certificate's interval arithmetic, the
    /// optimizer's fallback for |θ| ≥ 1e5 and this module's own tests.
    fn allowed(path: &str) -> bool {
        path.starts_with("src/plot/")
            || path.starts_with("src/optimize/certify/")
            || path == "src/objective_kernel.rs"
            || path == "src/math.rs"
            || path.ends_with("tests.rs")
            || path.contains("/tests_")
            || path.ends_with("_tests.rs")
    }

    fn rust_files(dir: &std::path::Path, out: &mut Vec<std::path::PathBuf>) {
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                rust_files(&path, out);
            } else if path.extension().is_some_and(|e| e == "rs") {
                out.push(path);
            }
        }
    }

    /// `text` up to its `#[cfg(test)]` module (a test helper function inside the code stays in).
    fn before_tests(text: &str) -> &str {
        let mut at = 0;
        while let Some(i) = text[at..].find("#[cfg(test)]\n") {
            let start = at + i;
            let next = text[start..].lines().nth(1).unwrap_or("").trim_start();
            if next.starts_with("mod ") || next.contains(" mod ") || next.starts_with("#[path") {
                return &text[..start];
            }
            at = start + 1;
        }
        text
    }

    #[test]
    fn the_library_computes_results_with_this_module() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
        let mut files = Vec::new();
        rust_files(&root.join("src"), &mut files);
        let mut offenders = Vec::new();
        for path in files {
            let name = path
                .strip_prefix(root)
                .unwrap()
                .to_string_lossy()
                .replace('\\', "/");
            if allowed(&name) {
                continue;
            }
            let text = std::fs::read_to_string(&path).unwrap();
            // Only the code before the file's test module.
            let code = before_tests(&text);
            for (i, line) in code.lines().enumerate() {
                let line = line.split("//").next().unwrap();
                if PLATFORM.iter().any(|p| line.contains(p)) {
                    offenders.push(format!("{name}:{}: {}", i + 1, line.trim()));
                }
            }
        }
        assert!(
            offenders.is_empty(),
            "platform math outside src/math.rs (use crate::math):\n{}",
            offenders.join("\n")
        );
    }
}
