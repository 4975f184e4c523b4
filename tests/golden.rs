//! Golden outputs: a fixed set of commands over the shipped formations whose machine-readable
//! outputs (JSON on stdout, result files, CSV time series, the aggregation timeline, the
//! reproduce summary and report) must stay identical, bit for bit, across refactors.
//!
//! Each output is normalized (JSON re-serialized with every `elapsed_s` removed, since wall-clock
//! times differ between runs) and compared with `tests/golden/<case>.<ext>`; outputs larger than
//! [`INLINE_LIMIT`] bytes are compared through a 64-bit FNV-1a hash kept in
//! `tests/golden/hashes.txt`. After an intended change, regenerate the files with
//! `OMNIFORM_BLESS=1 cargo test --release --test golden` and review the diff.

mod common;

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use common::Scratch;
use serde_json::Value;

/// Outputs up to this size are kept in full (readable diffs); larger ones as a hash.
const INLINE_LIMIT: usize = 64 * 1024;

/// One command: a case name, its arguments (`@NAME` is `formations/NAME`, `%NAME` a file in the
/// scratch directory) and the files it writes (scratch-relative) that are part of the golden set.
struct Case {
    name: &'static str,
    args: &'static [&'static str],
    files: &'static [&'static str],
}

const OPTIMIZED: [&str; 9] = [
    "chevron-faces",
    "flower-7",
    "grid-3x4",
    "hexagon-cage",
    "l-pentomino-faces",
    "line-4",
    "rectangle-2x3",
    "ring-12",
    "triangle",
];

const CASES: &[Case] = &[
    Case {
        name: "sim-rectangle-fig8",
        args: &[
            "simulate",
            "%rectangle-2x3.result.json",
            "--trajectory",
            "figure8",
            "--csv",
            "%sim-rectangle-fig8.csv",
        ],
        files: &["sim-rectangle-fig8.csv"],
    },
    Case {
        name: "sim-hexagon-fig8",
        args: &[
            "simulate",
            "%hexagon-cage.result.json",
            "--trajectory",
            "figure8",
            "--csv",
            "%sim-hexagon-fig8.csv",
        ],
        files: &["sim-hexagon-fig8.csv"],
    },
    Case {
        name: "sim-ring-circle-noise",
        args: &[
            "simulate",
            "%ring-12.result.json",
            "--trajectory",
            "circle:radius=0.3,spin=0.05",
            "--offset",
            "0.05,0,0.2",
            "--noise",
            "0.001",
            "--noise-psi",
            "0.01",
            "--seed",
            "5",
        ],
        files: &[],
    },
    Case {
        name: "sim-rectangle-payload",
        args: &[
            "simulate",
            "%rectangle-2x3.result.json",
            "--trajectory",
            "figure8",
            "--payload",
            "1.2",
            "--duration",
            "20",
        ],
        files: &[],
    },
    Case {
        name: "compare-rectangle",
        args: &[
            "compare",
            "%rectangle-2x3.result.json",
            "--trajectory",
            "figure8",
            "--json",
        ],
        files: &[],
    },
    Case {
        name: "compare-hexagon",
        args: &[
            "compare",
            "%hexagon-cage.result.json",
            "--trajectory",
            "figure8",
            "--json",
        ],
        files: &[],
    },
    Case {
        name: "compare-line",
        args: &[
            "compare",
            "@line-4.json",
            "--trajectory",
            "line:direction=1.5708",
            "--json",
        ],
        files: &[],
    },
    Case {
        name: "track-circle",
        args: &[
            "track-module",
            "--trajectory",
            "circle",
            "--radius",
            "0.25",
            "--csv",
            "%track-circle.csv",
        ],
        files: &["track-circle.csv"],
    },
    Case {
        name: "track-figure8-noise",
        args: &[
            "track-module",
            "--trajectory",
            "figure8",
            "--noise",
            "0.001",
            "--seed",
            "3",
        ],
        files: &[],
    },
    Case {
        name: "aggregate-hexagon",
        args: &[
            "aggregate",
            "@hexagon-cage.json",
            "--object",
            "cylinder:radius=0.045",
            "--start",
            "random:seed=1",
            "--trajectory",
            "figure8",
            "--out",
            "%agg",
            "--no-animation",
        ],
        files: &["agg/report.json", "agg/timeline.json"],
    },
    Case {
        name: "aggregate-not-caged",
        args: &[
            "aggregate",
            "@rectangle-2x3.json",
            "--object",
            "cylinder:radius=0.03",
            "--start",
            "random:seed=4",
            "--trajectory",
            "line",
        ],
        files: &[],
    },
    Case {
        name: "reproduce-quick",
        args: &["reproduce", "--quick", "--out", "%repro"],
        files: &["repro/summary.json", "repro/report.md"],
    },
    Case {
        name: "sweep-rings",
        args: &["sweep", "ring:n=3..8", "@", "--out", "%sweep.jsonl"],
        files: &["sweep.jsonl"],
    },
];

/// 64-bit FNV-1a.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// Removes every `elapsed_s` key, recursively.
fn strip_times(v: &mut Value) {
    match v {
        Value::Object(map) => {
            map.remove("elapsed_s");
            map.values_mut().for_each(strip_times);
        }
        Value::Array(items) => items.iter_mut().for_each(strip_times),
        _ => {}
    }
}

/// JSON documents (one, or one per line) re-serialized without wall-clock times; other text as is.
fn normalize(name: &str, bytes: &[u8]) -> Vec<u8> {
    let text = String::from_utf8_lossy(bytes);
    let json_line = |line: &str| -> String {
        let mut v: Value = serde_json::from_str(line)
            .unwrap_or_else(|e| panic!("{name}: not JSON ({e}): {line:.200}"));
        strip_times(&mut v);
        serde_json::to_string_pretty(&v).expect("serialize")
    };
    if name.ends_with(".jsonl") {
        text.lines()
            .map(json_line)
            .collect::<Vec<_>>()
            .join("\n")
            .into_bytes()
    } else if name.ends_with(".json") || name.ends_with(".stdout") {
        if text.trim().is_empty() {
            Vec::new()
        } else {
            json_line(&text).into_bytes()
        }
    } else {
        bytes.to_vec()
    }
}

fn golden_dir() -> PathBuf {
    common::crate_path("tests/golden")
}

fn expand(arg: &str, scratch: &Scratch) -> String {
    if let Some(rest) = arg.strip_prefix('@') {
        common::formation_arg(rest)
    } else if let Some(rest) = arg.strip_prefix('%') {
        scratch.arg(rest)
    } else {
        arg.to_string()
    }
}

/// Runs every case and returns the normalized outputs by golden file name.
fn outputs() -> BTreeMap<String, Vec<u8>> {
    let scratch = Scratch::new("golden");
    let mut out = BTreeMap::new();
    let record =
        |out: &mut BTreeMap<String, Vec<u8>>, key: String, code: Option<i32>, stdout: &[u8]| {
            out.insert(format!("{key}.exit"), format!("{code:?}\n").into_bytes());
            out.insert(
                format!("{key}.stdout"),
                normalize(&format!("{key}.stdout"), stdout),
            );
        };
    for name in OPTIMIZED {
        let result = format!("{name}.result.json");
        let run = scratch.run(&[
            "optimize",
            &common::formation_arg(&format!("{name}.json")),
            "--out",
            &scratch.arg(&result),
        ]);
        run.expect_code(0, name);
        record(
            &mut out,
            format!("optimize-{name}"),
            run.code,
            &run.raw_stdout,
        );
        let bytes = std::fs::read(scratch.path(&result)).expect("result file");
        out.insert(result.clone(), normalize(&result, &bytes));
    }
    for case in CASES {
        let args: Vec<String> = case.args.iter().map(|a| expand(a, &scratch)).collect();
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let run = scratch.run(&args);
        assert!(
            !run.stderr.contains("panicked"),
            "{}: panicked\n{}",
            case.name,
            run.describe()
        );
        record(&mut out, case.name.to_string(), run.code, &run.raw_stdout);
        for file in case.files {
            let bytes = std::fs::read(scratch.path(file))
                .unwrap_or_else(|e| panic!("{}: {file}: {e}", case.name));
            let key = format!("{}.{}", case.name, file.replace('/', "-"));
            out.insert(key.clone(), normalize(&key, &bytes));
        }
    }
    out
}

fn read_hashes(path: &Path) -> BTreeMap<String, String> {
    std::fs::read_to_string(path)
        .unwrap_or_default()
        .lines()
        .filter_map(|l| l.split_once(' '))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

#[test]
fn outputs_match_the_golden_files() {
    let dir = golden_dir();
    let outputs = outputs();
    if std::env::var_os("OMNIFORM_BLESS").is_some() {
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create tests/golden");
        let mut hashes = String::new();
        for (key, bytes) in &outputs {
            if bytes.len() > INLINE_LIMIT {
                hashes.push_str(&format!("{key} {:016x} {}\n", fnv1a(bytes), bytes.len()));
            } else {
                std::fs::write(dir.join(key), bytes).expect("write golden file");
            }
        }
        std::fs::write(dir.join("hashes.txt"), hashes).expect("write hashes");
        return;
    }
    let hashes = read_hashes(&dir.join("hashes.txt"));
    let mut differ = Vec::new();
    for (key, bytes) in &outputs {
        let same = match hashes.get(key) {
            Some(expected) => *expected == format!("{:016x} {}", fnv1a(bytes), bytes.len()),
            None => std::fs::read(dir.join(key)).ok().as_deref() == Some(bytes.as_slice()),
        };
        if !same {
            differ.push(key.clone());
        }
    }
    assert!(
        differ.is_empty(),
        "outputs differ from tests/golden (rerun with OMNIFORM_BLESS=1 to see the diff): {differ:?}"
    );
    // Every golden file is still produced.
    let listed: Vec<String> = std::fs::read_dir(&dir)
        .expect("tests/golden")
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n != "hashes.txt")
        .chain(hashes.keys().cloned())
        .collect();
    let missing: Vec<&String> = listed
        .iter()
        .filter(|k| !outputs.contains_key(*k))
        .collect();
    assert!(
        missing.is_empty(),
        "golden files no command writes: {missing:?}"
    );
}

#[test]
fn normalization_drops_only_wall_clock_times() {
    let a = normalize(
        "x.json",
        br#"{"a":1.5,"elapsed_s":0.1,"b":{"elapsed_s":2,"c":[1,2]}}"#,
    );
    let b = normalize(
        "x.json",
        br#"{"a":1.5,"elapsed_s":9.9,"b":{"elapsed_s":7,"c":[1,2]}}"#,
    );
    assert_eq!(a, b);
    let c = normalize("x.json", br#"{"a":1.5000000000000002,"b":{"c":[1,2]}}"#);
    assert_ne!(a, c, "a one-ulp change must show");
    assert_ne!(fnv1a(b"abc"), fnv1a(b"abd"));
}
