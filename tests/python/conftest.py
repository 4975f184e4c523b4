"""Shared fixtures: the repository root, the built CLI binary and a runner for it."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
FORMATIONS = sorted((ROOT / "formations").glob("*.json"))


def cli_path() -> Path:
    """The `omniform` binary built by `cargo build --release` (OMNIFORM_BIN overrides)."""
    return Path(os.environ.get("OMNIFORM_BIN", ROOT / "target" / "release" / "omniform"))


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI with arguments; returns the CompletedProcess (text mode, no check)."""
    binary = cli_path()
    if not binary.exists():
        pytest.fail(f"{binary} not found: run `cargo build --release` first")

    def run(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run(
            [str(binary), *map(str, args)], cwd=ROOT, capture_output=True, text=True
        )

    return run


def without_elapsed(result: dict) -> dict:
    """A result dict with the wall-clock `optimization.elapsed_s` removed (it differs per run)."""
    out = json.loads(json.dumps(result))
    out.get("optimization", {}).pop("elapsed_s", None)
    return out


def cli_error(proc: subprocess.CompletedProcess) -> str:
    """The CLI's error message (stderr's `error: ` line without the prefix); asserts exit 2."""
    assert proc.returncode == 2, proc.stderr
    lines = [ln for ln in proc.stderr.splitlines() if ln.startswith("error: ")]
    assert lines, proc.stderr
    return lines[-1][len("error: ") :]
