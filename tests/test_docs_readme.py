"""Every python block of the README and of the docs pages runs verbatim from a fresh directory.

Each ```python block is written to a file in an empty temporary directory and run
there as a subprocess (nothing from the checkout on the path but the installed
package): it must exit 0 and print something. Blocks that need a file use one the
package ships or one from example-robot-data, so they run from an installed wheel too.
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
PAGES = [README, *sorted((ROOT / "docs").glob("*.md"))]
# a bare ```python fence; the examples page's ```python title="..." blocks include the
# scripts of examples/ (pymdownx.snippets), which tests/test_docs_examples.py runs
BLOCK = re.compile(r"^```python\n(.*?)^```", re.DOTALL | re.MULTILINE)
TIMEOUT = 180  # [s] per block


def _blocks() -> list[tuple[str, int, str]]:
    out = []
    for page in PAGES:
        for i, code in enumerate(BLOCK.findall(page.read_text())):
            out.append((page.relative_to(ROOT).as_posix(), i, code))
    return out


BLOCKS = _blocks()


def test_readme_has_blocks_and_keeps_the_two_commands():
    text = README.read_text()
    assert sum(1 for p, _, _ in BLOCKS if p == "README.md") >= 5
    for command in ("make run", "make test", "make docs", "pip install", "FFCT_URDF_DIR"):
        assert command in text, command
    assert "## Architecture" in text


def test_readme_images_exist():
    links = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", README.read_text())
    assert links
    for link in links:
        assert (ROOT / link).is_file(), link


@pytest.mark.parametrize(("page", "index", "code"), BLOCKS,
                         ids=[f"{p}#{i}" for p, i, _ in BLOCKS])
def test_block_runs(page: str, index: int, code: str, tmp_path: Path):
    script = tmp_path / f"block{index}.py"
    script.write_text(code)
    env = dict(os.environ, MPLBACKEND="Agg", PYTHONDONTWRITEBYTECODE="1")
    env.pop("PYTHONPATH", None)
    proc = subprocess.run([sys.executable, script.name], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=TIMEOUT, check=False)
    assert proc.returncode == 0, f"{page} block {index} failed:\n{code}\n{proc.stderr}"
    assert proc.stdout.strip(), f"{page} block {index} printed nothing"
