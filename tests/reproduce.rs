//! `omniform reproduce --quick` writes the whole study: report.md, every figure it links, summary.json.

use std::process::Command;

#[test]
fn reproduce_quick_writes_the_report_and_every_linked_figure() {
    let dir = std::env::temp_dir().join(format!("omniform-reproduce-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let out = Command::new(env!("CARGO_BIN_EXE_omniform"))
        .args(["reproduce", "--quick", "--out"])
        .arg(&dir)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{stderr}");
    let summary: serde_json::Value =
        serde_json::from_slice(&out.stdout).expect("summary JSON on stdout");
    let on_disk: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary, on_disk);
    for key in [
        "hexagon-cage",
        "rectangle-2x3",
        "comparison",
        "payload",
        "tracking_errors",
    ] {
        assert!(summary.get(key).is_some(), "summary lacks {key}");
    }
    // The hexagon cage's optimum is certified: gap 0.
    assert!(summary["hexagon-cage"]["gap"].as_f64().unwrap() <= 1e-9);

    let report = std::fs::read_to_string(dir.join("report.md")).unwrap();
    for heading in [
        "## 1. Heading optimization",
        "## 2. Heading configurations",
        "## 3. Case 1",
        "## 4. Case 2",
        "## 5. Case 3",
        "## 6. Case 4",
        "## Tracking errors",
        "## Where we differ from the paper",
        "From the paper",
    ] {
        assert!(report.contains(heading), "report.md lacks {heading:?}");
    }
    // Sections are numbered 1, 2, ... in the order they appear, and references follow them.
    let numbers: Vec<usize> = report
        .lines()
        .filter_map(|l| l.strip_prefix("## "))
        .filter_map(|h| h.split_once(". ").and_then(|(n, _)| n.parse().ok()))
        .collect();
    assert_eq!(numbers, (1..=6).collect::<Vec<_>>());
    assert!(report.contains("## 2. Heading configurations") && report.contains("see §2:"));
    assert!(
        !report.contains(".md §"),
        "the report cites no internal notes"
    );
    // Every linked figure exists and is a PNG (or GIF for the animation).
    let mut links = 0;
    for part in report.split("](").skip(1) {
        let target = &part[..part.find(')').unwrap()];
        let bytes = std::fs::read(dir.join(target)).unwrap_or_else(|e| panic!("{target}: {e}"));
        assert!(
            &bytes[1..4] == b"PNG" || &bytes[..3] == b"GIF",
            "{target} is not a PNG or GIF"
        );
        links += 1;
    }
    assert!(links >= 7, "only {links} figures linked");
    // Payload degrades tracking: RMS position error grows with mass.
    let p = summary["payload"].as_array().unwrap();
    let rms = |k: usize| {
        let e = p[k]["rms_error"].as_array().unwrap();
        e[0].as_f64().unwrap().hypot(e[1].as_f64().unwrap())
    };
    assert!(rms(0) < rms(1) && rms(1) < rms(2));
    let _ = std::fs::remove_dir_all(&dir);
}
