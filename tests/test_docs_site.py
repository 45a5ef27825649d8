"""The documentation site: a strict build, the embedded animations, the reST conversion."""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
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


@pytest.fixture(scope="module")
def site(tmp_path_factory) -> Path:
    """The site, built once with warnings as errors."""
    out = tmp_path_factory.mktemp("site") / "site"
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    proc = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir",
                           str(out)], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=300, check=False)
    assert proc.returncode == 0, proc.stderr[-4000:]
    return out


@needs_docs
def test_site_builds_strict(site: Path):
    api = (site / "api" / "robot" / "index.html").read_text()
    assert 'id="ffct.robot.Robot"' in api and "with_payload" in api
    # a Sphinx role became a link to the object it names
    catalog = (site / "api" / "catalog" / "index.html").read_text()
    assert 'href="../robot/#ffct.robot.Robot' in catalog or \
        'href="../robot/index.html#ffct.robot.Robot' in catalog
    # the new packages have their reference pages
    for page, name in (("tasks", "ffct.tasks.RelativePoseTask"), ("solve", "ffct.solve.Equation"),
                       ("viz", "ffct.viz.animation_html"), ("peers", "ffct.peers.PEERS"),
                       ("bench", "ffct.bench.run_suite")):
        assert f'id="{name}"' in (site / "api" / page / "index.html").read_text(), name


def _iframes(page: Path) -> list[Path]:
    """The files the page's iframes load, resolved against the page (query dropped)."""
    srcs = re.findall(r'<iframe[^>]*\ssrc="([^"?#]+)', page.read_text())
    return [(page.parent / src).resolve() for src in srcs]


@needs_docs
def test_animations_are_embedded_and_copied(site: Path):
    for page, asset in (("simulation", "endpoint_planar.html"),
                        ("visualization", "endpoint_spacecraft_dual.html")):
        frames = _iframes(site / page / "index.html")
        assert frames == [(site / "assets" / asset).resolve()], (page, frames)
        assert frames[0].read_bytes() == (ROOT / "docs" / "assets" / asset).read_bytes()


BROWSER = next((shutil.which(b) for b in ("chromium", "chromium-browser", "google-chrome")
                if shutil.which(b)), None)


@needs_docs
@pytest.mark.skipif(BROWSER is None, reason="no Chromium found (apt-get install -y chromium)")
def test_embedded_animation_is_drawn_in_chromium(site: Path, tmp_path: Path):
    """The simulation page, opened from disk: the iframe's WebGL scene shows the red body."""
    pytest.importorskip("PIL")
    from PIL import Image

    shot = tmp_path / "simulation.png"
    flags = ["--headless", "--no-sandbox", "--use-angle=swiftshader",
             "--enable-unsafe-swiftshader", "--disable-background-networking",
             "--disable-component-update", "--disable-sync", "--no-first-run",
             "--hide-scrollbars", "--window-size=1100,1000", "--virtual-time-budget=8000",
             f"--user-data-dir={tmp_path / 'profile'}", f"--screenshot={shot}"]
    subprocess.run([BROWSER, *flags, (site / "simulation" / "index.html").as_uri()],
                   check=True, timeout=120, capture_output=True)
    rgb = np.asarray(Image.open(shot).convert("RGB"), dtype=int)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    red = (r > 130) & (g < 90) & (b < 90) & (r - g > 60)
    # the body box fills tens of thousands of pixels; the page itself (theme, legend
    # squares in the iframe's HTML overlay) has a few hundred red ones at most
    assert red.sum() > 10_000, red.sum()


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
