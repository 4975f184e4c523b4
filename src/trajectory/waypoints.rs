//! Splined waypoints: a natural cubic spline per coordinate through (t, x, y, ψ) read from a CSV
//! or JSON file.

use std::path::{Path, PathBuf};

use super::{wrap_angle, Sample, TrajectoryError};

/// Splined waypoints: per coordinate a natural cubic spline through (t_k, value_k).
#[derive(Debug, Clone, PartialEq)]
pub struct Waypoints {
    /// The file they came from (for reports).
    pub file: PathBuf,
    /// Knot times, s, strictly increasing from 0.
    pub times: Vec<f64>,
    /// Knot values per coordinate (x m, y m, ψ rad unwrapped).
    pub values: [Vec<f64>; 3],
    /// Second derivatives at the knots per coordinate (natural: 0 at both ends).
    pub second: [Vec<f64>; 3],
}

impl Waypoints {
    /// Reads waypoints from a CSV (`t,x,y[,psi]`, header optional) or JSON file (array of
    /// `{"t", "x", "y", "psi"}` objects, `psi` optional, or `{"waypoints": [...]}`).
    pub fn from_path(path: &Path) -> Result<Waypoints, TrajectoryError> {
        let text = std::fs::read_to_string(path).map_err(|source| TrajectoryError::Io {
            file: path.to_path_buf(),
            source,
        })?;
        let is_json = path
            .extension()
            .and_then(|e| e.to_str())
            .is_some_and(|e| e.eq_ignore_ascii_case("json"))
            || text.trim_start().starts_with(['[', '{']);
        let rows = if is_json {
            parse_json_rows(&text, path)?
        } else {
            parse_csv_rows(&text, path)?
        };
        Waypoints::from_rows(path, &rows)
    }

    /// Builds the splines from (t, x, y, ψ) rows; times must be strictly increasing.
    pub fn from_rows(file: &Path, rows: &[[f64; 4]]) -> Result<Waypoints, TrajectoryError> {
        let bad = |location: String, message: String| TrajectoryError::Waypoints {
            file: file.to_path_buf(),
            location,
            message,
        };
        if rows.len() < 2 {
            return Err(bad(
                "waypoints".into(),
                format!("need at least 2 waypoints, found {}", rows.len()),
            ));
        }
        for (k, w) in rows.windows(2).enumerate() {
            if w[1][0] <= w[0][0] {
                return Err(bad(
                    format!("waypoint {}", k + 1),
                    format!(
                        "t = {} does not increase (previous t = {}); times must be strictly increasing",
                        w[1][0], w[0][0]
                    ),
                ));
            }
        }
        let t0 = rows[0][0];
        let times: Vec<f64> = rows.iter().map(|r| r[0] - t0).collect();
        let mut psi: Vec<f64> = rows.iter().map(|r| r[3]).collect();
        for k in 1..psi.len() {
            let d = wrap_angle(psi[k] - psi[k - 1]);
            psi[k] = psi[k - 1] + d;
        }
        let values = [
            rows.iter().map(|r| r[1]).collect::<Vec<_>>(),
            rows.iter().map(|r| r[2]).collect::<Vec<_>>(),
            psi,
        ];
        let second = [
            natural_spline(&times, &values[0]),
            natural_spline(&times, &values[1]),
            natural_spline(&times, &values[2]),
        ];
        Ok(Waypoints {
            file: file.to_path_buf(),
            times,
            values,
            second,
        })
    }

    /// The splined reference at `t` (s); before 0 and after the last knot it holds still.
    pub fn sample(&self, t: f64) -> Sample {
        let n = self.times.len();
        let last = self.times[n - 1];
        let mut out = Sample {
            pose: [0.0; 3],
            velocity: [0.0; 3],
            acceleration: [0.0; 3],
        };
        if t <= 0.0 || t >= last {
            let k = if t <= 0.0 { 0 } else { n - 1 };
            for c in 0..3 {
                out.pose[c] = self.values[c][k];
            }
            return out;
        }
        // Segment k with times[k] <= t < times[k+1].
        let k = self
            .times
            .partition_point(|&x| x <= t)
            .saturating_sub(1)
            .min(n - 2);
        let (ta, tb) = (self.times[k], self.times[k + 1]);
        let h = tb - ta;
        let a = (tb - t) / h;
        let b = (t - ta) / h;
        for c in 0..3 {
            let (ya, yb) = (self.values[c][k], self.values[c][k + 1]);
            let (ma, mb) = (self.second[c][k], self.second[c][k + 1]);
            out.pose[c] =
                a * ya + b * yb + ((a * a * a - a) * ma + (b * b * b - b) * mb) * h * h / 6.0;
            out.velocity[c] =
                (yb - ya) / h + (-(3.0 * a * a - 1.0) * ma + (3.0 * b * b - 1.0) * mb) * h / 6.0;
            out.acceleration[c] = a * ma + b * mb;
        }
        out
    }
}

/// Second derivatives of the natural cubic spline through (t_k, y_k) (Thomas algorithm).
fn natural_spline(t: &[f64], y: &[f64]) -> Vec<f64> {
    let n = t.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    // Interior equations: h_{k-1} m_{k-1} + 2(h_{k-1}+h_k) m_k + h_k m_{k+1} = 6(Δ_k − Δ_{k-1}).
    let mut diag = vec![0.0; n];
    let mut rhs = vec![0.0; n];
    for k in 1..n - 1 {
        let (h0, h1) = (t[k] - t[k - 1], t[k + 1] - t[k]);
        diag[k] = 2.0 * (h0 + h1);
        rhs[k] = 6.0 * ((y[k + 1] - y[k]) / h1 - (y[k] - y[k - 1]) / h0);
    }
    for k in 2..n - 1 {
        let h0 = t[k] - t[k - 1];
        let w = h0 / diag[k - 1];
        diag[k] -= w * h0;
        rhs[k] -= w * rhs[k - 1];
    }
    for k in (1..n - 1).rev() {
        let h1 = t[k + 1] - t[k];
        m[k] = (rhs[k] - h1 * m[k + 1]) / diag[k];
    }
    m
}

fn parse_csv_rows(text: &str, path: &Path) -> Result<Vec<[f64; 4]>, TrajectoryError> {
    let bad = |line: usize, message: String| TrajectoryError::Waypoints {
        file: path.to_path_buf(),
        location: format!("line {line}"),
        message,
    };
    let mut rows = Vec::new();
    let mut columns: Option<Vec<String>> = None;
    for (i, line) in text.lines().enumerate() {
        let line_no = i + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let cells: Vec<&str> = line.split(',').map(str::trim).collect();
        if rows.is_empty() && columns.is_none() && cells[0].parse::<f64>().is_err() {
            let names: Vec<String> = cells.iter().map(|c| c.to_ascii_lowercase()).collect();
            for required in ["t", "x", "y"] {
                if !names.iter().any(|n| n == required) {
                    return Err(bad(
                        line_no,
                        format!("header has no \"{required}\" column (expected t,x,y[,psi])"),
                    ));
                }
            }
            columns = Some(names);
            continue;
        }
        let names = columns.clone().unwrap_or_else(|| {
            ["t", "x", "y", "psi"][..cells.len().clamp(3, 4)]
                .iter()
                .map(|s| s.to_string())
                .collect()
        });
        if cells.len() != names.len() {
            return Err(bad(
                line_no,
                format!("expected {} values, found {}", names.len(), cells.len()),
            ));
        }
        let mut row = [0.0; 4];
        for (name, cell) in names.iter().zip(&cells) {
            let v: f64 = cell
                .parse()
                .map_err(|_| bad(line_no, format!("{name}: \"{cell}\" is not a number")))?;
            if !v.is_finite() {
                return Err(bad(line_no, format!("{name}: {v} is not finite")));
            }
            match name.as_str() {
                "t" => row[0] = v,
                "x" => row[1] = v,
                "y" => row[2] = v,
                "psi" => row[3] = v,
                other => return Err(bad(line_no, format!("unknown column \"{other}\""))),
            }
        }
        rows.push(row);
    }
    Ok(rows)
}

fn parse_json_rows(text: &str, path: &Path) -> Result<Vec<[f64; 4]>, TrajectoryError> {
    let bad = |location: String, message: String| TrajectoryError::Waypoints {
        file: path.to_path_buf(),
        location,
        message,
    };
    let value: serde_json::Value = serde_json::from_str(text).map_err(|e| {
        bad(
            format!("line {} column {}", e.line(), e.column()),
            format!("malformed JSON: {e}"),
        )
    })?;
    let list = match &value {
        serde_json::Value::Array(a) => a,
        serde_json::Value::Object(o) => match o.get("waypoints") {
            Some(serde_json::Value::Array(a)) if o.len() == 1 => a,
            _ => {
                return Err(bad(
                    "top level".into(),
                    "expected an array of waypoints or {\"waypoints\": [...]}".into(),
                ))
            }
        },
        _ => {
            return Err(bad(
                "top level".into(),
                "expected an array of waypoints".into(),
            ))
        }
    };
    let mut rows = Vec::with_capacity(list.len());
    for (k, item) in list.iter().enumerate() {
        let obj = item.as_object().ok_or_else(|| {
            bad(
                format!("waypoints[{k}]"),
                "expected an object {\"t\", \"x\", \"y\", \"psi\"}".into(),
            )
        })?;
        let mut row = [0.0; 4];
        for key in obj.keys() {
            if !["t", "x", "y", "psi"].contains(&key.as_str()) {
                return Err(bad(
                    format!("waypoints[{k}].{key}"),
                    "unknown field (expected t, x, y, psi)".into(),
                ));
            }
        }
        for (slot, key) in ["t", "x", "y", "psi"].iter().enumerate() {
            match obj.get(*key) {
                Some(v) => {
                    row[slot] = v.as_f64().filter(|v| v.is_finite()).ok_or_else(|| {
                        bad(
                            format!("waypoints[{k}].{key}"),
                            format!("expected a finite number, found {v}"),
                        )
                    })?
                }
                None if *key == "psi" => {}
                None => return Err(bad(format!("waypoints[{k}].{key}"), "missing field".into())),
            }
        }
        rows.push(row);
    }
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::super::tests::check_derivatives;
    use super::super::Trajectory;
    use super::*;
    use std::f64::consts::TAU;

    #[test]
    fn spline_derivatives_match_finite_differences_and_pass_through_knots() {
        let rows = [
            [1.0, 0.0, 0.0, 3.0],
            [3.0, 0.1, 0.05, -3.0], // ψ jumps across ±π: unwrapped
            [4.0, 0.2, 0.0, 2.9],
            [7.0, 0.1, -0.2, 2.0],
        ];
        let w = Waypoints::from_rows(Path::new("w.csv"), &rows).unwrap();
        let tr = Trajectory::Waypoints(w);
        assert_eq!(tr.default_duration(), 6.0);
        let times: Vec<f64> = (0..60).map(|k| 0.05 + k as f64 * 0.1).collect();
        check_derivatives(&tr, &times, 1e-6);
        let s = tr.sample(2.0);
        assert!((s.pose[0] - 0.1).abs() < 1e-15 && (s.pose[1] - 0.05).abs() < 1e-15);
        // Unwrapped: 3 → −3 is a step of 2π − 6 ≈ 0.283, not −6.
        assert!((s.pose[2] - (3.0 + TAU - 6.0)).abs() < 1e-12);
        // Natural ends: zero second derivative.
        let e = tr.sample(1e-12);
        assert!(e.acceleration.iter().all(|a| a.abs() < 1e-9));
    }

    #[test]
    fn waypoint_files_parse_and_report_their_errors() {
        let dir = std::env::temp_dir().join(format!("omniform-wp-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let good_csv = dir.join("a.csv");
        std::fs::write(&good_csv, "t,x,y,psi\n0,0,0,0\n5,0.1,0,0.2\n10,0.2,0.1,0\n").unwrap();
        let good_json = dir.join("a.json");
        std::fs::write(
            &good_json,
            r#"[{"t":0,"x":0,"y":0,"psi":0},{"t":5,"x":0.1,"y":0,"psi":0.2},{"t":10,"x":0.2,"y":0.1}]"#,
        )
        .unwrap();
        for f in [&good_csv, &good_json] {
            let tr = Trajectory::parse(&format!("waypoints:{}", f.display())).unwrap();
            assert_eq!(tr.default_duration(), 10.0);
            assert!((tr.sample(5.0).pose[0] - 0.1).abs() < 1e-15);
        }
        let bad = [
            ("b1.csv", "t,x,y\n0,0,0\n0,1,1\n", "strictly increasing"),
            ("b2.csv", "t,x,y\n0,0,0\n1,abc,1\n", "line 3: x"),
            ("b3.csv", "time,x,y\n0,0,0\n1,1,1\n", "no \"t\" column"),
            ("b4.csv", "0,0,0\n", "at least 2"),
            (
                "b5.json",
                r#"[{"t":0,"x":0,"y":0},{"t":1,"x":0,"z":0}]"#,
                "waypoints[1].z",
            ),
            (
                "b6.json",
                r#"[{"t":0,"x":0,"y":0},{"t":1,"x":"a","y":0}]"#,
                "waypoints[1].x",
            ),
            ("b7.json", r#"[{"t":0,"x":0,"y":0"#, "malformed JSON"),
        ];
        for (name, text, needle) in bad {
            let f = dir.join(name);
            std::fs::write(&f, text).unwrap();
            let e = Trajectory::parse(&format!("waypoints:{}", f.display()))
                .unwrap_err()
                .to_string();
            assert!(e.contains(needle) && e.contains(name), "{name}: {e}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }
}
