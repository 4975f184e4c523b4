//! The statically linked executable of `cargo build-static` (target/static/omniform): it has no
//! dynamic loader, and it writes the same results as the default build, bit for bit, on every
//! shipped formation and on a sweep.
//!
//! It runs when `OMNIFORM_STATIC_BINARY` names that executable (CI builds it and sets it, README
//! "Static build"); without it the test says so and checks nothing, since a static build left
//! from older code would differ for a reason that is not a defect.

mod common;

use std::path::PathBuf;
use std::process::Command;

use common::{Scratch, SHIPPED};
use serde_json::Value;

/// The static executable named by `OMNIFORM_STATIC_BINARY`, if set.
fn static_binary() -> Option<PathBuf> {
    let path = PathBuf::from(std::env::var_os("OMNIFORM_STATIC_BINARY")?);
    assert!(
        path.is_file(),
        "OMNIFORM_STATIC_BINARY={} is not a file (run `cargo build-static`)",
        path.display()
    );
    Some(path)
}

/// Whether the ELF file `bytes` has a PT_INTERP program header (asks for a dynamic loader).
fn has_interpreter(bytes: &[u8]) -> bool {
    assert!(
        bytes.len() > 64 && &bytes[..4] == b"\x7fELF" && bytes[4] == 2 && bytes[5] == 1,
        "not a 64-bit little-endian ELF file"
    );
    let u64_at = |at: usize| u64::from_le_bytes(bytes[at..at + 8].try_into().unwrap()) as usize;
    let u16_at = |at: usize| u16::from_le_bytes(bytes[at..at + 2].try_into().unwrap()) as usize;
    let u32_at = |at: usize| u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap());
    let (phoff, phentsize, phnum) = (u64_at(0x20), u16_at(0x36), u16_at(0x38));
    (0..phnum).any(|k| u32_at(phoff + k * phentsize) == 3)
}

/// `value` without the fields that hold wall-clock times.
fn without_times(mut value: Value) -> Value {
    if let Some(o) = value.get_mut("optimization").and_then(Value::as_object_mut) {
        assert!(o.remove("elapsed_s").is_some(), "a result has elapsed_s");
    }
    value
}

/// Runs `binary` with `args` and returns its standard output (exit status 0 required).
fn output_of(binary: &PathBuf, args: &[&str]) -> Vec<u8> {
    let out = Command::new(binary).args(args).output().unwrap();
    assert!(
        out.status.success(),
        "{} {args:?}: {}",
        binary.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

#[test]
fn the_static_build_has_no_loader_and_writes_the_default_builds_results() {
    let Some(fixed) = static_binary() else {
        eprintln!("OMNIFORM_STATIC_BINARY is not set: the static build is not checked");
        return;
    };
    let default = PathBuf::from(env!("CARGO_BIN_EXE_omniform"));
    assert!(
        has_interpreter(&std::fs::read(&default).unwrap()),
        "the default build asks for the dynamic loader (the check can tell the two apart)"
    );
    assert!(
        !has_interpreter(&std::fs::read(&fixed).unwrap()),
        "{} asks for a dynamic loader",
        fixed.display()
    );
    for name in SHIPPED {
        let path = common::formation_arg(name);
        let args = ["optimize", path.as_str()];
        let [a, b] = [&default, &fixed]
            .map(|bin| without_times(serde_json::from_slice(&output_of(bin, &args)).unwrap()));
        assert_eq!(a, b, "{name}: the two builds' results differ");
    }
    let s = Scratch::new("static_sweep");
    let [a, b] = [("default", &default), ("static", &fixed)].map(|(tag, bin)| {
        let out = s.arg(&format!("{tag}.csv"));
        output_of(bin, &["sweep", "polyhex:n=3..6", "--out", &out]);
        let text = std::fs::read_to_string(&out).unwrap();
        // Every column but the wall-clock one (the last).
        text.lines()
            .map(|l| l.rsplit_once(',').map_or(l, |(rest, _)| rest).to_string())
            .collect::<Vec<_>>()
    });
    assert!(a.len() > 1 && a[0].starts_with("name,"), "{:?}", a.first());
    assert_eq!(a, b, "the two builds' sweep rows differ");
}
