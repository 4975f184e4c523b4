//! Every subcommand's `--help` has examples, and they name only files a fresh checkout has
//! (`formations/`, `examples/`) or that an example (of any `--help`) writes first.

mod common;

use std::collections::BTreeSet;

use common::{crate_path, run_in};

const SUBCOMMANDS: [&str; 10] = [
    "optimize",
    "export",
    "check",
    "plot",
    "sweep",
    "simulate",
    "compare",
    "reproduce",
    "track-module",
    "aggregate",
];

/// Options whose value is a file or directory the command writes.
const OUTPUT_OPTIONS: [&str; 8] = [
    "--out",
    "-o",
    "--csv",
    "--plot",
    "--results",
    "--summary",
    "--ros-params",
    ">",
];

/// The help text of `omniform [sub] --help`.
fn help(sub: Option<&str>) -> String {
    let mut args: Vec<&str> = sub.into_iter().collect();
    args.push("--help");
    let run = run_in(&crate_path("."), &args, None);
    run.expect_code(0, "--help");
    run.stdout
}

/// The example command lines of a help text (lines starting with `omniform `, continuations joined).
fn example_lines(text: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut continued = false;
    for line in text.lines() {
        let t = line.trim();
        let body = t.split(" # ").next().unwrap_or(t).trim();
        if continued {
            out.last_mut()
                .unwrap()
                .push_str(body.trim_end_matches('\\'));
        } else if body.starts_with("omniform ") || body.starts_with("cat ") {
            out.push(body.trim_end_matches('\\').to_string());
        } else {
            continue;
        }
        continued = body.ends_with('\\');
    }
    out
}

/// A token that names a file or directory: `x.json`, `x.csv`, `dir/`, after a `waypoints:` prefix.
fn path_like(token: &str) -> Option<&str> {
    let t = token.strip_prefix("waypoints:").unwrap_or(token);
    let named = [".json", ".csv", ".jsonl", ".yaml"]
        .iter()
        .any(|e| t.ends_with(e))
        || (t.ends_with('/') && !t.contains('='));
    named.then_some(t)
}

#[test]
fn every_help_has_examples_whose_input_files_exist() {
    let texts: Vec<(String, String)> = std::iter::once((String::from("omniform"), help(None)))
        .chain(SUBCOMMANDS.map(|s| (s.to_string(), help(Some(s)))))
        .collect();
    let mut written = BTreeSet::new();
    let mut inputs = Vec::new();
    for (name, text) in &texts {
        let lines = example_lines(text);
        assert!(!lines.is_empty(), "`{name} --help` has no example");
        for line in lines {
            let tokens: Vec<&str> = line.split_whitespace().collect();
            for (k, tok) in tokens.iter().enumerate() {
                let Some(p) = path_like(tok) else { continue };
                let after_output = k > 0 && OUTPUT_OPTIONS.contains(&tokens[k - 1]);
                if after_output {
                    written.insert(p.trim_end_matches('/').to_string());
                } else {
                    inputs.push((name.clone(), line.clone(), p.to_string()));
                }
            }
        }
    }
    let root = crate_path(".");
    let shipped = |p: &str| {
        (p.starts_with("formations/") || p.starts_with("examples/")) && root.join(p).exists()
    };
    // A glob (`results/*.json`, `ph.*.csv`) is fine when something written matches its prefix.
    let globbed = |p: &str| {
        p.split_once('*').is_some_and(|(prefix, _)| {
            written
                .iter()
                .any(|w| format!("{w}/").starts_with(prefix) || w.starts_with(prefix))
        })
    };
    let missing: Vec<_> = inputs
        .iter()
        .filter(|(_, _, p)| {
            !(shipped(p) || written.contains(p.trim_end_matches('/')) || globbed(p))
        })
        .collect();
    assert!(
        missing.is_empty(),
        "help examples read files nothing ships or writes: {missing:#?}"
    );
}

#[test]
fn help_shows_plain_defaults() {
    let text = help(Some("optimize"));
    assert!(!text.contains("0.000000001"), "{text}");
    assert!(text.contains("[default: 1e-9]"), "{text}");
    assert_eq!(
        "1e-9".parse::<f64>(),
        Ok(omniform::optimize::certify::DEFAULT_TOLERANCE)
    );
    let certify = text.split("--certify\n").nth(1).unwrap_or_default();
    let first = certify.split("--certify-tol").next().unwrap_or_default();
    assert!(
        !first.contains("column"),
        "optimize's --certify speaks of sweep columns: {first}"
    );
}

#[test]
fn directory_options_say_they_are_created_and_file_options_need_their_directory() {
    for (sub, option) in [
        ("aggregate", "--out"),
        ("reproduce", "--out"),
        ("sweep", "--results"),
    ] {
        let text = help(Some(sub));
        let doc = text
            .split(&format!("{option} <"))
            .nth(1)
            .unwrap_or_default();
        let doc = doc.split("\n  -").next().unwrap_or_default();
        assert!(
            doc.contains("created"),
            "`{sub} {option}` does not say it is created: {doc}"
        );
    }
    let text = help(None);
    assert!(text.contains("its directory must exist"), "{text}");
}
