//! README.md's and docs/*.md's examples run as written: every command of every ```sh block, in
//! order (each document in its own scratch copy of `formations/` and `examples/`, what a fresh
//! checkout has), through `sh` so
//! globs and line continuations work as they do for a reader. `omniform …` and
//! `cargo run --release -- …` both run the binary under test. A trailing `# exits N` comment
//! gives the expected exit status (0 otherwise); a comment containing `not run by
//! tests/readme.rs` marks the few commands that need a cluster, and `cargo test` / `cargo
//! install` / `cargo build` / `pip install` lines (build steps) are not run. Every ```json formation example must be a
//! valid formation, with as many modules as the shipped file of the same name.

mod common;

use std::path::Path;
use std::process::Command;

use common::{crate_path, Scratch};
use serde_json::Value;

/// The marker of a command the test does not run.
const SKIP_MARKER: &str = "not run by tests/readme.rs";

/// Build and install steps that appear in README.md but are not examples of omniform.
const NOT_RUN: [&str; 4] = ["cargo test", "cargo install", "cargo build", "pip install"];

/// One command of a ```sh block.
#[derive(Debug, Clone, PartialEq)]
struct Example {
    /// 1-based line of README.md where the command starts.
    line: usize,
    /// The command as `sh` runs it (continuations joined, `cargo run --release --` → `omniform`).
    command: String,
    /// Expected exit status.
    exit: i32,
    /// Run it (false: marked, or a cargo command that is not an example).
    run: bool,
}

/// The trailing `# …` comment of a command line (after whitespace), if any.
fn comment(command: &str) -> Option<&str> {
    command.find(" #").map(|k| command[k + 2..].trim())
}

/// The expected exit status written as `# exits N` (0 when there is none).
fn expected_exit(command: &str, line: usize) -> i32 {
    let Some(c) = comment(command) else { return 0 };
    let Some(rest) = c.find("exits ").map(|k| &c[k + 6..]) else {
        return 0;
    };
    let digits: String = rest.chars().take_while(char::is_ascii_digit).collect();
    digits
        .parse()
        .unwrap_or_else(|_| panic!("README.md:{line}: `# exits` must be followed by a number"))
}

/// Classifies one joined command line of a ```sh block.
fn example(line: usize, text: &str) -> Example {
    let text = text.trim();
    let command = match text.strip_prefix("cargo run --release -- ") {
        Some(rest) => format!("omniform {rest}"),
        None => text.to_string(),
    };
    let skipped = comment(&command).is_some_and(|c| c.contains(SKIP_MARKER));
    let cargo = NOT_RUN.iter().any(|c| command.starts_with(c));
    assert!(
        command.starts_with("omniform ") || cargo || skipped,
        "README.md:{line}: a ```sh command is neither `omniform …`, a known build step nor marked: {command}"
    );
    Example {
        line,
        exit: expected_exit(&command, line),
        run: !skipped && !cargo,
        command,
    }
}

/// Every command of every ```sh block of `readme`, in order: comment-only lines dropped, lines
/// ending in `\` joined with the next.
fn examples(readme: &str) -> Vec<Example> {
    let mut out = Vec::new();
    let mut in_sh = false;
    let mut pending: Option<(usize, String)> = None;
    for (k, raw) in readme.lines().enumerate() {
        let t = raw.trim();
        if !in_sh {
            in_sh = t == "```sh";
            continue;
        }
        if t == "```" {
            assert!(pending.is_none(), "README.md:{}: block ends in `\\`", k + 1);
            in_sh = false;
            continue;
        }
        let (start, mut text) = pending.take().unwrap_or((k + 1, String::new()));
        if text.is_empty() && (t.is_empty() || t.starts_with('#')) {
            continue;
        }
        match t.strip_suffix('\\') {
            Some(head) => {
                text.push_str(head);
                pending = Some((start, text));
            }
            None => {
                text.push_str(t);
                out.push(example(start, &text));
            }
        }
    }
    out
}

/// Copies the directory `from` into `to`, recursively.
fn copy_dir(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap() {
        let e = e.unwrap();
        let target = to.join(e.file_name());
        if e.file_type().unwrap().is_dir() {
            copy_dir(&e.path(), &target);
        } else {
            std::fs::copy(e.path(), target).unwrap();
        }
    }
}

/// Runs `command` with `sh` in `dir`, the binary under test first on PATH as `omniform`.
fn run_sh(dir: &Path, command: &str) -> (Option<i32>, String, String) {
    let bin = Path::new(env!("CARGO_BIN_EXE_omniform"));
    let bin_dir = bin.parent().expect("the binary has a directory");
    assert_eq!(bin.file_name().unwrap(), "omniform");
    let path = std::env::var("PATH").unwrap_or_default();
    let out = Command::new("sh")
        .arg("-c")
        .arg(command)
        .current_dir(dir)
        .env("PATH", format!("{}:{path}", bin_dir.display()))
        .output()
        .expect("run sh");
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// README.md, then every docs/*.md in name order, as (name, text).
fn documents() -> Vec<(String, String)> {
    let mut docs: Vec<_> = std::fs::read_dir(crate_path("docs"))
        .expect("read docs/")
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    docs.sort();
    std::iter::once(crate_path("README.md"))
        .chain(docs)
        .map(|p| {
            let name = p
                .strip_prefix(crate_path("."))
                .unwrap_or(&p)
                .display()
                .to_string();
            (name, std::fs::read_to_string(&p).expect("read a document"))
        })
        .collect()
}

#[test]
fn the_parser_joins_continuations_maps_cargo_run_and_reads_markers() {
    let text = "intro\n```sh\n# a comment\ncargo run --release -- optimize a.json \\\n    --out b.json\n\
                omniform check bad.json   # exits 1\n\nomniform sweep x --shard 1/8  # not run by tests/readme.rs: cluster\n\
                cargo test --release\n```\n```json\n{\"omniform\": 1}\n```\nomniform outside\n";
    let ex = examples(text);
    assert_eq!(ex.len(), 4, "{ex:?}");
    assert_eq!(ex[0].command, "omniform optimize a.json --out b.json");
    assert_eq!((ex[0].line, ex[0].exit, ex[0].run), (4, 0, true));
    assert_eq!((ex[1].exit, ex[1].run), (1, true));
    assert_eq!((ex[2].exit, ex[2].run), (0, false));
    assert!(!ex[3].run);
}

#[test]
#[should_panic(expected = "neither")]
fn an_unknown_command_in_a_block_is_an_error() {
    examples("```sh\nrm -rf results\n```\n");
}

#[test]
fn every_readme_and_docs_command_runs_in_order_with_its_documented_exit_code() {
    let docs: Vec<(String, Vec<Example>)> = documents()
        .into_iter()
        .map(|(name, text)| (name, examples(&text)))
        .collect();
    let all: Vec<&Example> = docs.iter().flat_map(|(_, e)| e).collect();
    let readme_runs = docs[0].1.iter().filter(|e| e.run).count();
    assert!(
        readme_runs >= 9,
        "README.md: only {readme_runs} commands found"
    );
    let skipped: Vec<&&Example> = all
        .iter()
        .filter(|e| !e.run && e.command.starts_with("omniform"))
        .collect();
    assert!(
        skipped.len() <= 3,
        "keep the list of skipped examples short: {skipped:?}"
    );
    for (doc, examples) in &docs {
        run_in_fresh_checkout(doc, examples);
    }
}

/// Runs the commands of `doc` in order in a scratch copy of `formations/` and `examples/`.
fn run_in_fresh_checkout(doc: &str, examples: &[Example]) {
    let scratch = Scratch::new("readme");
    for dir in ["formations", "examples"] {
        copy_dir(&crate_path(dir), &scratch.path(dir));
    }
    for e in examples.iter().filter(|e| e.run) {
        let (code, stdout, stderr) = run_sh(&scratch.0, &e.command);
        let tail: String = stderr
            .chars()
            .rev()
            .take(3000)
            .collect::<Vec<_>>()
            .into_iter()
            .rev()
            .collect();
        assert_eq!(
            code,
            Some(e.exit),
            "{doc}:{}: `{}` exited {code:?}, documented {}\n--- stdout (start) ---\n{}\n--- stderr (end) ---\n{tail}",
            e.line,
            e.command,
            e.exit,
            stdout.chars().take(2000).collect::<String>(),
        );
        assert!(
            !stderr.contains("panicked"),
            "{doc}:{}: `{}` panicked\n{stderr}",
            e.line,
            e.command
        );
    }
}

/// The ```json blocks of README.md that hold a formation (an object with `modules`).
fn formation_blocks(readme: &str) -> Vec<(usize, Value)> {
    let mut out = Vec::new();
    let mut block: Option<(usize, String)> = None;
    for (k, line) in readme.lines().enumerate() {
        match (&mut block, line.trim()) {
            (None, "```json") => block = Some((k + 2, String::new())),
            (Some(_), "```") => {
                let (start, text) = block.take().unwrap();
                let v: Value = serde_json::from_str(&text)
                    .unwrap_or_else(|e| panic!("README.md:{start}: not JSON: {e}"));
                if v.get("modules").is_some() {
                    out.push((start, v));
                }
            }
            (Some((_, text)), _) => {
                text.push_str(line);
                text.push('\n');
            }
            (None, _) => {}
        }
    }
    out
}

#[test]
fn the_schema_examples_are_valid_formations_that_match_their_names() {
    let blocks: Vec<(usize, Value)> = documents()
        .iter()
        .flat_map(|(_, text)| formation_blocks(text))
        .collect();
    assert!(
        blocks.len() >= 2,
        "found {} formation examples",
        blocks.len()
    );
    let scratch = Scratch::new("readme-json");
    for (k, (line, v)) in blocks.iter().enumerate() {
        let file = scratch.write(&format!("example-{k}.json"), &v.to_string());
        let run = scratch.run(&[
            "plot",
            &file,
            "--out",
            &scratch.arg(&format!("example-{k}.svg")),
        ]);
        run.expect_code(0, &format!("README.md:{line}: the schema example"));
        let name = v["name"].as_str().unwrap_or_default();
        let shipped = crate_path("formations").join(format!("{name}.json"));
        if let Ok(text) = std::fs::read_to_string(&shipped) {
            let shipped: Value = serde_json::from_str(&text).unwrap();
            assert_eq!(
                v["modules"].as_array().map(Vec::len),
                shipped["modules"].as_array().map(Vec::len),
                "README.md:{line}: the example named {name:?} has a different number of modules \
                 than formations/{name}.json"
            );
        }
    }
}

/// The keys of the `[name]` table of Cargo.toml, as (key, value) text pairs.
fn cargo_table(name: &str) -> Vec<(String, String)> {
    let text = std::fs::read_to_string(crate_path("Cargo.toml")).unwrap();
    let header = format!("[{name}]");
    text.lines()
        .skip_while(|l| l.trim() != header)
        .skip(1)
        .take_while(|l| !l.trim_start().starts_with('['))
        .filter_map(|l| l.split_once('='))
        .map(|(k, v)| (k.trim().to_string(), v.trim().to_string()))
        .collect()
}

#[test]
fn release_builds_carry_no_debug_info_but_bench_and_profiling_builds_do() {
    let debug = |table: &str| {
        cargo_table(table)
            .into_iter()
            .find(|(k, _)| k == "debug")
            .map(|(_, v)| v)
    };
    let release = debug("profile.release");
    assert!(
        matches!(release.as_deref(), None | Some("false" | "0" | "\"none\"")),
        "[profile.release] debug = {release:?}: `cargo install` users get a binary with debug info"
    );
    assert_eq!(debug("profile.bench").as_deref(), Some("1"));
    assert_eq!(debug("profile.profiling").as_deref(), Some("1"));
    assert!(cargo_table("profile.profiling").contains(&("inherits".into(), "\"release\"".into())));
}
