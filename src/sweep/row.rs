//! Sweep output rows (CSV or JSON Lines), reading them back for `--resume`, and the summary.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde_json::{json, Value};

use crate::optimize::Solution;

/// The columns of a sweep row, in order.
pub const COLUMNS: [&str; 12] = [
    "name",
    "n",
    "objective",
    "cond",
    "sigma_max",
    "sigma_min",
    "lower_bound",
    "gap",
    "rank",
    "headings",
    "evaluations",
    "elapsed_s",
];

/// The columns `sweep --certify` appends to every row.
pub const CERTIFY_COLUMNS: [&str; 2] = ["certified_lower_bound", "status"];

/// The CSV header line (with its newline).
pub fn csv_header() -> String {
    format!("{}\n", COLUMNS.join(","))
}

/// The CSV header line of a sweep with or without `--certify` (with its newline).
pub fn csv_header_for(certified: bool) -> String {
    if certified {
        format!("{},{}\n", COLUMNS.join(","), CERTIFY_COLUMNS.join(","))
    } else {
        csv_header()
    }
}

/// Whether a record's fields are one of the CSV header lines (with or without `--certify`).
pub fn is_csv_header(fields: &[String]) -> bool {
    let plain = fields.len() == COLUMNS.len();
    let certified = fields.len() == COLUMNS.len() + CERTIFY_COLUMNS.len();
    (plain || certified)
        && fields
            .iter()
            .zip(COLUMNS.iter().chain(CERTIFY_COLUMNS.iter()))
            .all(|(f, c)| f == c)
}

/// The certificate columns of a row: certified lower bound and whether it is proven.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowCertificate {
    /// Certified lower bound of f over all headings.
    pub lower_bound: f64,
    /// Whether the certificate is "proven".
    pub proven: bool,
}

impl RowCertificate {
    fn status(&self) -> &'static str {
        if self.proven {
            "proven"
        } else {
            "open"
        }
    }

    fn parse(lower_bound: f64, status: &str) -> Result<RowCertificate, String> {
        let proven = match status {
            "proven" => true,
            "open" => false,
            other => return Err(format!("status: `{other}` is not proven or open")),
        };
        Ok(RowCertificate {
            lower_bound,
            proven,
        })
    }
}

/// Output format of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// Comma-separated values with a header line; headings space-separated.
    Csv,
    /// One JSON object per line; headings an array.
    Jsonl,
}

/// One optimized formation.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// Formation name.
    pub name: String,
    /// Number of modules.
    pub n: usize,
    /// f = cond + σ_max².
    pub objective: f64,
    /// cond(M).
    pub cond: f64,
    /// σ_max(M), 1/m.
    pub sigma_max: f64,
    /// σ_min(M), 1/m.
    pub sigma_min: f64,
    /// Certified lower bound.
    pub lower_bound: f64,
    /// objective − lower_bound.
    pub gap: f64,
    /// Numerical rank of M.
    pub rank: usize,
    /// Headings, radians in [0, π).
    pub headings: Vec<f64>,
    /// Objective evaluations.
    pub evaluations: u64,
    /// Wall-clock seconds.
    pub elapsed_s: f64,
    /// The certificate columns (`sweep --certify` only).
    pub certificate: Option<RowCertificate>,
}

impl SweepRow {
    /// The row of a solution.
    pub fn new(name: &str, s: &Solution) -> SweepRow {
        let e = &s.evaluation;
        SweepRow {
            name: name.to_string(),
            n: s.headings.len(),
            objective: s.objective,
            cond: e.cond,
            sigma_max: e.sigma_max,
            sigma_min: e.sigma_min,
            lower_bound: s.lower_bound,
            gap: s.gap,
            rank: e.rank,
            headings: s.headings.clone(),
            evaluations: s.evaluations,
            elapsed_s: s.elapsed_s,
            certificate: s.certificate.as_ref().map(|c| RowCertificate {
                lower_bound: c.lower_bound,
                proven: c.status == crate::optimize::certify::CertificateStatus::Proven,
            }),
        }
    }

    /// One output line, newline included.
    pub fn line(&self, format: Format) -> String {
        match format {
            Format::Csv => self.csv_line(),
            Format::Jsonl => {
                let num = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
                let mut v = json!({
                    "name": self.name,
                    "n": self.n,
                    "objective": num(self.objective),
                    "cond": num(self.cond),
                    "sigma_max": num(self.sigma_max),
                    "sigma_min": num(self.sigma_min),
                    "lower_bound": num(self.lower_bound),
                    "gap": num(self.gap),
                    "rank": self.rank,
                    "headings": self.headings,
                    "evaluations": self.evaluations,
                    "elapsed_s": round6(self.elapsed_s),
                });
                if let (Some(c), Some(m)) = (&self.certificate, v.as_object_mut()) {
                    m.insert("certified_lower_bound".into(), num(c.lower_bound));
                    m.insert("status".into(), json!(c.status()));
                }
                format!("{v}\n")
            }
        }
    }

    fn csv_line(&self) -> String {
        // `{:?}` is the shortest round-trip form, with an exponent for tiny and huge values.
        let headings: Vec<String> = self.headings.iter().map(|h| format!("{h:?}")).collect();
        let mut fields = vec![
            self.name.clone(),
            self.n.to_string(),
            format!("{:?}", self.objective),
            format!("{:?}", self.cond),
            format!("{:?}", self.sigma_max),
            format!("{:?}", self.sigma_min),
            format!("{:?}", self.lower_bound),
            format!("{:?}", self.gap),
            self.rank.to_string(),
            headings.join(" "),
            self.evaluations.to_string(),
            format!("{:?}", round6(self.elapsed_s)),
        ];
        if let Some(c) = &self.certificate {
            fields.push(format!("{:?}", c.lower_bound));
            fields.push(c.status().to_string());
        }
        csv_record(&fields)
    }

    /// Parses a line written by [`SweepRow::line`] (without its newline; a CSV line is one
    /// record, whose quoted name may hold line breaks).
    pub fn parse(line: &str, format: Format) -> Result<SweepRow, String> {
        match format {
            Format::Csv => {
                let records = csv_records(line.as_bytes())?;
                let f = match records.as_slice() {
                    [one] => &one.fields,
                    _ => return Err(format!("expected one CSV record, found {}", records.len())),
                };
                SweepRow::from_csv_fields(f)
            }
            Format::Jsonl => SweepRow::from_jsonl(line),
        }
    }

    /// The row of one CSV record's fields, in [`COLUMNS`] order.
    pub fn from_csv_fields(f: &[String]) -> Result<SweepRow, String> {
        let certified_len = COLUMNS.len() + CERTIFY_COLUMNS.len();
        if f.len() != COLUMNS.len() && f.len() != certified_len {
            return Err(format!(
                "expected {} or {certified_len} fields, found {}",
                COLUMNS.len(),
                f.len()
            ));
        }
        let num = |i: usize| -> Result<f64, String> {
            f[i].parse::<f64>()
                .map_err(|_| format!("{}: `{}` is not a number", COLUMNS[i], f[i]))
        };
        let int = |i: usize| -> Result<u64, String> {
            f[i].parse::<u64>()
                .map_err(|_| format!("{}: `{}` is not an integer", COLUMNS[i], f[i]))
        };
        let headings = f[9]
            .split_whitespace()
            .map(|h| h.parse::<f64>().map_err(|_| format!("headings: `{h}`")))
            .collect::<Result<Vec<f64>, String>>()?;
        Ok(SweepRow {
            name: f[0].clone(),
            n: int(1)? as usize,
            objective: num(2)?,
            cond: num(3)?,
            sigma_max: num(4)?,
            sigma_min: num(5)?,
            lower_bound: num(6)?,
            gap: num(7)?,
            rank: int(8)? as usize,
            headings,
            evaluations: int(10)?,
            elapsed_s: num(11)?,
            certificate: if f.len() == certified_len {
                let lb = f[12]
                    .parse::<f64>()
                    .map_err(|_| format!("certified_lower_bound: `{}` is not a number", f[12]))?;
                Some(RowCertificate::parse(lb, &f[13])?)
            } else {
                None
            },
        })
    }

    /// The row of one JSON Lines line.
    fn from_jsonl(line: &str) -> Result<SweepRow, String> {
        let v: Value = serde_json::from_str(line).map_err(|e| e.to_string())?;
        let num = |k: &str| -> Result<f64, String> {
            match v.get(k) {
                Some(Value::Null) => Ok(f64::INFINITY),
                Some(x) => x.as_f64().ok_or_else(|| format!("{k}: not a number")),
                None => Err(format!("missing `{k}`")),
            }
        };
        let int = |k: &str| -> Result<u64, String> {
            v.get(k)
                .and_then(Value::as_u64)
                .ok_or_else(|| format!("{k}: missing or not an integer"))
        };
        let headings = v
            .get("headings")
            .and_then(Value::as_array)
            .ok_or("headings: missing or not an array")?
            .iter()
            .map(|h| {
                h.as_f64()
                    .ok_or_else(|| "headings: not a number".to_string())
            })
            .collect::<Result<Vec<f64>, String>>()?;
        Ok(SweepRow {
            name: v
                .get("name")
                .and_then(Value::as_str)
                .ok_or("name: missing or not a string")?
                .to_string(),
            n: int("n")? as usize,
            objective: num("objective")?,
            cond: num("cond")?,
            sigma_max: num("sigma_max")?,
            sigma_min: num("sigma_min")?,
            lower_bound: num("lower_bound")?,
            gap: num("gap")?,
            rank: int("rank")? as usize,
            headings,
            evaluations: int("evaluations")?,
            elapsed_s: num("elapsed_s")?,
            certificate: match v.get("status").and_then(Value::as_str) {
                Some(status) => Some(RowCertificate::parse(
                    num("certified_lower_bound")?,
                    status,
                )?),
                None => None,
            },
        })
    }
}

fn round6(x: f64) -> f64 {
    (x * 1e6).round() / 1e6
}

/// One CSV record (RFC 4180 via the `csv` crate: a field is quoted when it holds a comma, a
/// quote or a line break, quotes doubled), terminated by a line feed.
pub fn csv_record(fields: &[String]) -> String {
    let mut w = csv::WriterBuilder::new()
        .terminator(csv::Terminator::Any(b'\n'))
        .from_writer(Vec::new());
    // Writing to memory cannot fail; an error would only leave the record empty.
    let _ = w.write_record(fields);
    let bytes = w.into_inner().unwrap_or_default();
    String::from_utf8(bytes).unwrap_or_default()
}

/// One CSV record as read back: its fields, 1-based line of its start, and the byte offset just
/// past it (past its terminator when it has one).
#[derive(Debug, Clone, PartialEq)]
pub struct CsvRecord {
    /// The fields, unquoted.
    pub fields: Vec<String>,
    /// Line where the record starts (1-based).
    pub line: u64,
    /// Byte offset of the end of the record in the input.
    pub end: usize,
}

/// Every record of `bytes` (no header handling), with the `csv` crate's RFC 4180 reader; a record
/// may span lines inside quotes. Errors on text that is not UTF-8.
pub fn csv_records(bytes: &[u8]) -> Result<Vec<CsvRecord>, String> {
    let mut reader = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(bytes);
    let mut out = Vec::new();
    let mut record = csv::StringRecord::new();
    loop {
        let line = reader.position().line();
        match reader.read_record(&mut record) {
            Ok(true) => out.push(CsvRecord {
                fields: record.iter().map(str::to_string).collect(),
                line,
                end: reader.position().byte() as usize,
            }),
            Ok(false) => return Ok(out),
            Err(e) => return Err(format!("line {line}: {e}")),
        }
    }
}

/// A formation that could not be read or optimized.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Failure {
    /// The file (or spec) it came from.
    pub source: String,
    /// Why.
    pub reason: String,
}

#[derive(Debug, Clone)]
struct Group {
    count: usize,
    best: (String, f64),
    worst: (String, f64),
    objective: (f64, f64, f64),
    gap: (f64, f64, f64),
    certified: usize,
    proven: usize,
}

/// Per-n statistics of a sweep.
#[derive(Debug, Clone, Default)]
pub struct Summary {
    groups: BTreeMap<usize, Group>,
    /// Rows seen.
    pub rows: usize,
    /// Failures seen.
    pub failures: Vec<Failure>,
}

impl Summary {
    /// An empty summary.
    pub fn new() -> Summary {
        Summary::default()
    }

    /// Adds a row. Ties on the objective keep the earlier row.
    pub fn add(&mut self, row: &SweepRow) {
        self.rows += 1;
        let g = self.groups.entry(row.n).or_insert_with(|| Group {
            count: 0,
            best: (row.name.clone(), row.objective),
            worst: (row.name.clone(), row.objective),
            objective: (f64::INFINITY, 0.0, f64::NEG_INFINITY),
            gap: (f64::INFINITY, 0.0, f64::NEG_INFINITY),
            certified: 0,
            proven: 0,
        });
        g.count += 1;
        if let Some(c) = &row.certificate {
            g.certified += 1;
            g.proven += usize::from(c.proven);
        }
        if row.objective < g.best.1 {
            g.best = (row.name.clone(), row.objective);
        }
        if row.objective > g.worst.1 {
            g.worst = (row.name.clone(), row.objective);
        }
        for (acc, x) in [(&mut g.objective, row.objective), (&mut g.gap, row.gap)] {
            acc.0 = acc.0.min(x);
            acc.1 += x;
            acc.2 = acc.2.max(x);
        }
    }

    /// Records a failure.
    pub fn fail(&mut self, failure: Failure) {
        self.failures.push(failure);
    }

    /// Best (name, objective) per n, in increasing n.
    pub fn best_per_n(&self) -> Vec<(usize, String, f64)> {
        self.groups
            .iter()
            .map(|(n, g)| (*n, g.best.0.clone(), g.best.1))
            .collect()
    }

    /// The summary as JSON.
    pub fn to_json(&self) -> Value {
        let stats = |t: (f64, f64, f64), count: usize| {
            let num = |x: f64| if x.is_finite() { json!(x) } else { Value::Null };
            json!({"min": num(t.0), "mean": num(t.1 / count as f64), "max": num(t.2)})
        };
        let per_n: Vec<Value> = self
            .groups
            .iter()
            .map(|(n, g)| {
                let mut v = json!({
                    "n": n,
                    "count": g.count,
                    "best": {"name": g.best.0, "objective": g.best.1},
                    "worst": {"name": g.worst.0, "objective": g.worst.1},
                    "objective": stats(g.objective, g.count),
                    "gap": stats(g.gap, g.count),
                });
                if let (true, Some(m)) = (g.certified > 0, v.as_object_mut()) {
                    m.insert("certified".into(), json!(g.certified));
                    m.insert("proven".into(), json!(g.proven));
                }
                v
            })
            .collect();
        let failures: Vec<Value> = self
            .failures
            .iter()
            .map(|f| json!({"file": f.source, "reason": f.reason}))
            .collect();
        json!({
            "formations": self.rows,
            "failed": self.failures.len(),
            "per_n": per_n,
            "failures": failures,
        })
    }

    /// The human summary printed on stderr.
    pub fn to_text(&self) -> String {
        let mut s = format!(
            "sweep: {} formations optimized, {} failed\n",
            self.rows,
            self.failures.len()
        );
        for (n, g) in &self.groups {
            let c = g.count as f64;
            let _ = writeln!(
                s,
                "  n={n:<3} {:>6} shapes  best {} f={:.6}  worst {} f={:.6}  gap min/mean/max {:.3e}/{:.3e}/{:.3e}",
                g.count,
                g.best.0,
                g.best.1,
                g.worst.0,
                g.worst.1,
                g.gap.0,
                g.gap.1 / c,
                g.gap.2
            );
            if g.certified > 0 {
                let _ = writeln!(
                    s,
                    "         certificate: {} of {} proven",
                    g.proven, g.certified
                );
            }
        }
        for f in &self.failures {
            let _ = writeln!(s, "  failed: {}: {}", f.source, f.reason);
        }
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(name: &str) -> SweepRow {
        SweepRow {
            name: name.into(),
            n: 3,
            objective: 1916.3,
            cond: 1.5,
            sigma_max: 43.7,
            sigma_min: 29.1,
            lower_bound: 1916.29,
            gap: 0.01,
            rank: 3,
            headings: vec![0.5, 1.0, 3.0],
            evaluations: 1234,
            elapsed_s: 0.0012345678,
            certificate: None,
        }
    }

    #[test]
    fn certified_rows_round_trip_and_count_as_proven() {
        let mut s = Summary::new();
        for (k, proven) in [true, false, true].into_iter().enumerate() {
            let mut r = row(&format!("c{k}"));
            r.certificate = Some(RowCertificate {
                lower_bound: 1916.2999999,
                proven,
            });
            for format in [Format::Csv, Format::Jsonl] {
                let line = r.line(format);
                let back = SweepRow::parse(line.trim_end_matches('\n'), format).unwrap();
                assert_eq!(back.certificate, r.certificate, "{format:?} {line}");
            }
            s.add(&r);
        }
        let header: Vec<String> = csv_header_for(true)
            .trim_end()
            .split(',')
            .map(String::from)
            .collect();
        assert!(is_csv_header(&header));
        assert!(!is_csv_header(&header[..header.len() - 1]));
        let per_n = &s.to_json()["per_n"][0];
        assert_eq!(
            (per_n["certified"].as_u64(), per_n["proven"].as_u64()),
            (Some(3), Some(2))
        );
        assert!(s.to_text().contains("2 of 3 proven"));
    }

    #[test]
    fn csv_and_jsonl_round_trip() {
        for name in ["plain", "with,comma", "with \"quote\""] {
            let r = row(name);
            for format in [Format::Csv, Format::Jsonl] {
                let line = r.line(format);
                assert!(line.ends_with('\n') && line.matches('\n').count() == 1);
                let back = SweepRow::parse(line.trim_end_matches('\n'), format).unwrap();
                let mut want = r.clone();
                want.elapsed_s = round6(want.elapsed_s);
                assert_eq!(back, want, "{format:?} {line}");
            }
        }
        assert_eq!(csv_header().trim_end().split(',').count(), COLUMNS.len());
    }

    #[test]
    fn summary_best_worst() {
        let mut s = Summary::new();
        let mut a = row("a");
        a.objective = 2.0;
        let mut b = row("b");
        b.objective = 1.0;
        s.add(&a);
        s.add(&b);
        assert_eq!(s.best_per_n(), vec![(3, "b".to_string(), 1.0)]);
        let j = s.to_json();
        assert_eq!(j["per_n"][0]["worst"]["name"], "a");
        assert_eq!(j["per_n"][0]["count"], 2);
    }
}
