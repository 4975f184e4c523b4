"""sweep rows against the CLI's JSONL rows; the table helper; Ctrl-C between rows."""

from __future__ import annotations

import json
import shutil
import signal
import subprocess
import sys

import numpy as np
import pytest

import omniform
from conftest import ROOT, cli_error

INPUTS = ["ring:n=3..6", str(ROOT / "formations"), "grid:2x3"]


def strip(row: dict) -> dict:
    out = dict(row)
    out.pop("elapsed_s")
    out["headings"] = list(np.asarray(out["headings"]))
    return out


def test_rows_equal_cli_jsonl(cli, tmp_path):
    out = tmp_path / "rows.jsonl"
    proc = cli("sweep", *INPUTS, "--out", out, "--starts", "3", "--seed", "11")
    assert proc.returncode == 0, proc.stderr
    want = [json.loads(line) for line in out.read_text().splitlines()]
    it = omniform.sweep(INPUTS, starts=3, seed=11, threads=2)
    assert len(it) == len(want)
    rows = list(it)
    assert [strip(r) for r in rows] == [strip(r) for r in want]
    assert all(isinstance(r["headings"], np.ndarray) for r in rows)


def test_rows_do_not_depend_on_threads():
    one = [strip(r) for r in omniform.sweep("polyhex:n=3..5", threads=1)]
    two = [strip(r) for r in omniform.sweep("polyhex:n=3..5", threads=2)]
    assert one == two and len(one) == 3 + 7 + 22  # free polyhexes, OEIS A000228


def test_table_columns():
    rows = list(omniform.sweep(["ring:n=3..5", "line:n=3..4"]))
    table = omniform.sweep_table(rows)
    assert list(table["name"]) == [r["name"] for r in rows]
    assert table["n"].dtype == np.int64 and list(table["n"]) == [3, 4, 5, 3, 4]
    assert np.array_equal(table["gap"], [r["gap"] for r in rows])
    assert [len(h) for h in table["headings"]] == list(table["n"])


def test_bad_inputs(cli, tmp_path):
    want = cli_error(cli("sweep", "nowhere/", "--out", tmp_path / "x.csv"))
    with pytest.raises(omniform.SweepError) as err:
        omniform.sweep("nowhere/")
    assert str(err.value) == want and isinstance(err.value, ValueError)
    with pytest.raises(omniform.SweepError, match="polyhex"):
        omniform.sweep("polyhex:n=two")
    folder = tmp_path / "mixed"
    folder.mkdir()
    shutil.copy(ROOT / "formations" / "triangle.json", folder / "a.json")
    (folder / "b.json").write_text('{"modules": []}')
    it = omniform.sweep(folder)
    assert [r["name"] for r in it] == ["triangle"]
    assert len(it.failures) == 1 and it.failures[0]["source"].endswith("b.json")
    assert "field `modules`" in it.failures[0]["reason"]


CTRL_C = """
import os, signal, sys, threading, omniform
it = omniform.sweep("polyhex:n=3..10", threads=1)   # 38,957 shapes: about 100 s on one thread
first = next(it)
# SIGINT arrives while list() iterates in C (no bytecode runs between rows): only the
# extension's signal check between rows can turn it into KeyboardInterrupt.
threading.Timer(0.5, os.kill, (os.getpid(), signal.SIGINT)).start()
rows = []
try:
    rows = list(it)
except KeyboardInterrupt:
    # Interrupted between rows, not after the last one: rows are still left.
    left = next(it, None) is not None
    print("interrupted", "with rows left" if left else "at the end", file=sys.stderr)
    sys.exit(3 if left else 4)
print("finished", len(rows), file=sys.stderr)
"""


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX signals")
def test_ctrl_c_interrupts_a_long_sweep():
    proc = subprocess.run([sys.executable, "-c", CTRL_C], capture_output=True, text=True)
    assert proc.returncode == 3, proc.stderr
    assert "interrupted with rows left" in proc.stderr


def test_certified_rows_equal_cli_jsonl(cli, tmp_path):
    inputs = ["ring:n=3..5", "line:n=3..4"]
    out = tmp_path / "rows.jsonl"
    args = ("--starts", "2", "--certify", "--certify-limit", "300")
    proc = cli("sweep", *inputs, "--out", out, *args)
    assert proc.returncode == 0, proc.stderr
    want = [json.loads(line) for line in out.read_text().splitlines()]
    rows = list(omniform.sweep(inputs, starts=2, certify=True, certify_limit=300))
    assert [strip(r) for r in rows] == [strip(r) for r in want]
    # Rings close on the closed-form bound; every row has the two certificate keys.
    assert [r["status"] for r in rows[:3]] == ["proven"] * 3
    assert all(r["certified_lower_bound"] <= r["objective"] for r in rows)
    table = omniform.sweep_table(rows)
    assert list(table["status"]) == [r["status"] for r in rows]
    assert "status" not in next(iter(omniform.sweep("ring:n=3", starts=1)))
