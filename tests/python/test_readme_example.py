"""README's Python example: it runs as written (matplotlib stubbed when absent), imports only what
`pip install ".[plot]"` installs, and writes its own file with the CLI's default-seed headings."""

from __future__ import annotations

import json
import re
import sys
import tomllib
import types
from unittest import mock

from conftest import ROOT


def readme_python() -> str:
    text = (ROOT / "README.md").read_text()
    text = text[text.index("\n## Python\n") :]
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "README.md's Python section has no ```python block"
    return blocks[0]


def test_imports_are_installed_by_the_plot_extra():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    installed = {"omniform"} | {
        re.split(r"[<>=\[ ]", d)[0] for d in meta["dependencies"] + meta["optional-dependencies"]["plot"]
    }
    imports = re.findall(r"^(?:import|from) ([A-Za-z_]+)", readme_python(), flags=re.M)
    assert imports and set(imports) <= installed, (imports, installed)
    assert re.search(r'pip install "?\.\[plot\]"?', (ROOT / "README.md").read_text())


def test_runs_and_writes_its_own_file_with_the_cli_default_seed(tmp_path, monkeypatch, cli):
    (tmp_path / "formations").symlink_to(ROOT / "formations")
    monkeypatch.chdir(tmp_path)
    try:
        import matplotlib  # noqa: F401

        matplotlib.use("Agg")
    except ImportError:
        pyplot = mock.MagicMock()
        package = types.ModuleType("matplotlib")
        package.pyplot = pyplot
        monkeypatch.setitem(sys.modules, "matplotlib", package)
        monkeypatch.setitem(sys.modules, "matplotlib.pyplot", pyplot)
    code = readme_python()
    exec(compile(code, "README.md", "exec"), {})
    written = [p.name for p in tmp_path.iterdir() if p.name != "formations"]
    assert len(written) == 1, written
    # Not a file the README's main job (the sh examples) writes.
    sh = "".join(re.findall(r"```sh\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S))
    assert written[0] not in sh, written[0]
    ours = json.loads((tmp_path / written[0]).read_text())
    proc = cli("optimize", "formations/rectangle-2x3.json")
    assert proc.returncode == 0, proc.stderr
    theirs = json.loads(proc.stdout)
    assert [m["heading"] for m in ours["modules"]] == [m["heading"] for m in theirs["modules"]]
