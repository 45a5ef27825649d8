"""The documentation site builds with warnings as errors, and its reST conversion is right."""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
NEEDS = ("mkdocs", "mkdocstrings_handlers.python", "material", "griffe_sphinx")
MISSING = [m for m in NEEDS if importlib.util.find_spec(m.split(".")[0]) is None
           or importlib.util.find_spec(m) is None]
needs_docs = pytest.mark.skipif(bool(MISSING), reason="the docs extra is not installed "
                                f"(pip install '.[docs]'): no {', '.join(MISSING)}")


def _extension():
    spec = importlib.util.spec_from_file_location("rst_markup",
                                                  ROOT / "docs" / "_griffe" / "rst_markup.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@needs_docs
def test_site_builds_strict(tmp_path: Path):
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                           str(tmp_path / "site")], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr[-4000:]
    api = (tmp_path / "site" / "api" / "robot" / "index.html").read_text()
    assert 'id="ffct.robot.Robot"' in api and "with_payload" in api
    # a Sphinx role became a link to the object it names
    catalog = (tmp_path / "site" / "api" / "catalog" / "index.html").read_text()
    assert 'href="../robot/#ffct.robot.Robot' in catalog or \
        'href="../robot/index.html#ffct.robot.Robot' in catalog


@needs_docs
def test_rst_roles_tables_and_joined_parameters():
    import griffe

    ext = _extension()
    pkg = griffe.load("ffct", search_paths=[str(ROOT)])
    catalog = pkg["catalog"]
    text = ext.convert(pkg, catalog, "Build with :func:`load_robot` or :class:`~ffct.robot.Robot`"
                       " (:mod:`ffct.spacecraft`, :class:`numpy.ndarray`, :class:`ValueError`).")
    assert '<autoref identifier="ffct.robot.load_robot" optional>' \
           '<code>load_robot</code></autoref>' in text
    assert '<code>Robot</code>' in text and 'identifier="ffct.robot.model.Robot"' in text
    assert 'identifier="ffct.spacecraft"' in text
    assert "`numpy.ndarray`" in text and "`ValueError`" in text

    table = ext.convert_tables("====  ===\nname  nv\n====  ===\na     7\nb     13\n"
                               "      more\n====  ===")
    assert table.splitlines() == ["| name | nv |", "|---|---|", "| a | 7 |", "| b | 13 more |"]
    assert ext.convert_literal_blocks("Example::\n\n    x = 1") == "Example:\n\n    x = 1"
    joined = ext.split_joined_parameters("Args:\n    a, b: Shared.\n        More.\n    c: C.")
    assert joined.splitlines() == ["Args:", "    a: Shared.", "        More.",
                                   "    b: Shared.", "        More.", "    c: C."]


@needs_docs
def test_unknown_reference_is_reported(caplog):
    import griffe

    ext = _extension()
    pkg = griffe.load("ffct", search_paths=[str(ROOT)])
    with caplog.at_level("INFO"):
        out = ext.convert(pkg, pkg["catalog"], "See :func:`no_such_function`.")
        lenient = ext.convert(pkg, pkg["catalog"], "See :func:`no_such_function`.",
                              ("ffct.catalog",))
    assert out == lenient == "See `no_such_function`."
    levels = [r.levelname for r in caplog.records if "no_such_function" in r.getMessage()]
    assert levels == ["WARNING", "INFO"]
