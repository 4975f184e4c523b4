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
        "energy_under_physics",
        "traction_sweep",
        "payload_under_physics",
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
        "## 7. Energy under physics",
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
    assert_eq!(numbers, (1..=7).collect::<Vec<_>>());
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
        let e = &p[k]["rms_error"];
        e["x"].as_f64().unwrap().hypot(e["y"].as_f64().unwrap())
    };
    assert!(rms(0) < rms(1) && rms(1) < rms(2));
    energy_under_physics(&summary, &report);
    case3_states_and_one_error_statistic(&summary, &report);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Case 3 links the paper's Fig. 7b, and the tracking-error table says its statistic and uses it
/// for every row: over the whole run, so Case 1's maximum includes its 50 mm start offset.
fn case3_states_and_one_error_statistic(summary: &serde_json::Value, report: &str) {
    assert!(report.contains("](case3-states.png)"), "no Fig. 7b");
    let table = &report[report.find("## Tracking errors").unwrap()..];
    assert!(
        table.contains("One statistic for every row") && table.contains("whole run"),
        "the table does not say its statistic"
    );
    let rows = summary["tracking_errors"].as_array().unwrap();
    assert!(rows.len() >= 4);
    let max_x = rows[0]["max_error"]["x"].as_f64().unwrap();
    assert!(
        rows[0]["case"].as_str().unwrap().starts_with("Case 1") && max_x >= 0.05 - 1e-9,
        "Case 1's row is not over the whole run: max x error {max_x} m < its 0.05 m offset"
    );
    assert!(rows
        .iter()
        .all(|r| !r["case"].as_str().unwrap().contains("20 %")));
}

/// Every number of `v` (recursively) is finite; returns how many there were.
fn finite_numbers(v: &serde_json::Value) -> usize {
    match v {
        serde_json::Value::Number(n) => {
            assert!(n.as_f64().unwrap().is_finite(), "{n}");
            1
        }
        serde_json::Value::Array(a) => a.iter().map(finite_numbers).sum(),
        serde_json::Value::Object(o) => o.values().map(finite_numbers).sum(),
        _ => 0,
    }
}

/// The section "Energy under physics": its table, verdict and sweep, and its summary keys.
fn energy_under_physics(summary: &serde_json::Value, report: &str) {
    let section = &report[report.find("## 7. Energy under physics").unwrap()..];
    let section = &section[..section.find("## Tracking errors").unwrap()];
    assert!(section.contains(
        "| configuration | Σω² (rad²/s) | electrical (J) | copper loss (J) | RMS xy (mm) | slip (%) |"
    ));
    for name in [
        "optimized",
        "tangential",
        "parallel+rotated",
        "alternating",
        "random",
    ] {
        assert!(section.contains(&format!("| {name} | ")), "no row {name}");
    }
    let verdict = section
        .lines()
        .find(|l| l.starts_with("**Verdict** on the paper's claim"))
        .expect("a verdict sentence");
    assert!(
        verdict.contains(" J ") && verdict.contains("claim"),
        "{verdict}"
    );
    assert!(section.contains("**Traction sweep:**"));
    let e = &summary["energy_under_physics"];
    let configs = e["configurations"].as_array().unwrap();
    assert_eq!(configs.len(), 5);
    for c in configs {
        for k in ["energy", "electrical_energy_j", "copper_loss_j"] {
            assert!(c[k].as_f64().unwrap() > 0.0, "{k}: {c}");
        }
        assert!(c["copper_loss_j"].as_f64() < c["electrical_energy_j"].as_f64());
    }
    // The verdict follows the numbers: the least-energy configuration is the first row.
    let least = e["least_electrical"].as_str().unwrap();
    assert_eq!(
        e["optimized_least"].as_bool().unwrap(),
        least == "optimized"
    );
    assert!(verdict.contains(least));
    assert!(finite_numbers(e) > 20);
    let sweep = &summary["traction_sweep"];
    assert!(sweep["points"].as_array().unwrap().len() >= 3);
    assert!(finite_numbers(sweep) >= 9);
    assert!(finite_numbers(&summary["payload_under_physics"]) >= 9);
}
