"""The scripts in examples/ run as a user runs them, and write only where they are told.

Each example is run as a subprocess from an empty working directory, with TMPDIR
pointing into the test's own folder: it must exit 0, print something, leave the
working directory empty, and (for those that write files) put them in a new
temporary folder. The examples assert their own physics (exact torques, tracking
errors, executors agreeing), so a zero exit means more than "it imported".
"""

from __future__ import annotations

import ast
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
SCRIPTS = sorted(EXAMPLES.glob("*.py"))
TIMEOUT = 180  # [s] per script; each takes well under a minute on an idle 2-core machine


def _env(tmp: Path) -> dict[str, str]:
    env = dict(os.environ)
    env.update(TMPDIR=str(tmp), MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
    return env


def test_there_are_enough_examples():
    assert len(SCRIPTS) >= 6, [s.name for s in SCRIPTS]


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_example_shape(script: Path):
    """A one-line docstring summary, a main() and a main guard, as DESIGN.md asks."""
    tree = ast.parse(script.read_text())
    doc = ast.get_docstring(tree)
    assert doc, f"{script.name}: no module docstring"
    lines = doc.splitlines()
    assert lines[0].endswith(".") and (len(lines) == 1 or lines[1] == ""), \
        f"{script.name}: the docstring must start with a one-line summary"
    names = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert "main" in names, f"{script.name}: no main()"
    guards = [n for n in tree.body if isinstance(n, ast.If)
              and ast.unparse(n.test) == "__name__ == '__main__'"]
    assert guards, f"{script.name}: no `if __name__ == \"__main__\":` guard"


def test_examples_index_lists_every_script():
    index = (EXAMPLES / "README.md").read_text()
    listed = set(re.findall(r"`([a-z0-9_]+\.py)`", index))
    assert listed == {s.name for s in SCRIPTS}


def test_docs_examples_page_includes_every_script():
    page = (EXAMPLES.parent / "docs" / "examples.md").read_text()
    included = set(re.findall(r'^--8<-- "examples/([a-z0-9_]+\.py)"$', page, re.MULTILINE))
    assert included == {s.name for s in SCRIPTS}


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.stem)
def test_example_runs(script: Path, tmp_path: Path):
    if re.search(r"^import mujoco$", script.read_text(), re.MULTILINE):
        pytest.importorskip("mujoco", reason=f"{script.name} needs the 'mujoco' extra")
    cwd = tmp_path / "cwd"
    tmp = tmp_path / "tmp"
    cwd.mkdir()
    tmp.mkdir()
    proc = subprocess.run([sys.executable, str(script)], cwd=cwd, env=_env(tmp),
                          capture_output=True, text=True, timeout=TIMEOUT, check=False)
    assert proc.returncode == 0, f"{script.name} failed:\n{proc.stdout}\n{proc.stderr}"
    assert proc.stdout.strip(), f"{script.name} printed nothing"
    assert not any(cwd.iterdir()), f"{script.name} wrote into the working directory: " \
        f"{[p.name for p in cwd.iterdir()]}"
    if "--out" in script.read_text():
        written = [p for p in tmp.glob("ffct-*/*") if p.is_file()]
        assert any(p.suffix == ".png" for p in written), \
            f"{script.name}: no figure in its default output folder ({written})"
        assert all(p.stat().st_size > 0 for p in written)
