"""Progress bars that move: every long phase reports as it goes, ``--quiet`` silences it.

The bars are drawn on a fake terminal (a stream whose ``isatty`` is true) with redraws
at every update (``MININTERVAL = 0``), so that each update the code makes is seen: the
counts a bar shows must rise one step at a time to the total, and reach it while the
work is still running (before the function returns or the file is written).
"""

from __future__ import annotations

import io
import os
import re
import select
import time
from concurrent.futures import ThreadPoolExecutor

import pytest

from ffct import progress as progress_module
from ffct.analysis.paper import paper_case
from ffct.analysis.sweeps import default_factors, mass_sweep
from ffct.cli import main
from ffct.executor import SerialExecutor, chunk, chunk_progress
from ffct.progress import bar, counter, time_progress


class FakeTerminal(io.StringIO):
    def isatty(self) -> bool:
        return True


@pytest.fixture(autouse=True)
def every_update_drawn(monkeypatch):
    monkeypatch.setattr(progress_module, "MININTERVAL", 0.0)


def drawn_counts(text: str) -> list[tuple[float, float]]:
    """The ``n/total`` pairs a bar drew, in order."""
    return [(float(a), float(b)) for a, b in re.findall(r"(\d+(?:\.\d+)?)/(\d+(?:\.\d+)?)",
                                                        text)]


class Recorder:
    """A progress callback that keeps what it was told and forwards it to a bar."""

    def __init__(self, forward):
        self.calls: list[tuple[int, int]] = []
        self.forward = forward

    def __call__(self, done: int, total: int) -> None:
        self.calls.append((done, total))
        self.forward(done, total)


def test_a_serial_sweep_moves_point_by_point_to_its_total():
    factors = default_factors(13)
    term = FakeTerminal()
    with bar(len(factors), "body sweep", unit="point", stream=term) as b:
        rec = Recorder(counter(b))
        mass_sweep(paper_case().setup, "body", factors, progress=rec)
        drawn = term.getvalue()  # before the bar is closed
    assert rec.calls == [(k, 13) for k in range(1, 14)]  # one point at a time, in order
    counts = drawn_counts(drawn)
    assert counts[0] == (0, 13) and counts[-1] == (13, 13)
    assert [n for n, _ in counts] == sorted(n for n, _ in counts)
    assert "point" in drawn


def test_a_parallel_sweep_reports_points_never_ahead_of_the_work():
    factors = default_factors(13)
    rec = Recorder(lambda done, total: None)
    with ThreadPoolExecutor(2) as pool:
        mass_sweep(paper_case().setup, "body", factors, executor=pool, progress=rec)
    done = [d for d, _ in rec.calls]
    assert done == sorted(done) and done[-1] == 13 and {t for _, t in rec.calls} == {13}
    assert len(done) > 1  # chunks, not one report at the end


def test_chunk_progress_counts_items_and_serial_chunks_hold_one_item():
    items = list(range(7))
    assert chunk(items, SerialExecutor()) == [[i] for i in items]
    seen = []
    report = chunk_progress(lambda d, t: seen.append((d, t)), [[0, 1, 2], [3, 4, 5], [6]])
    for k in (1, 2, 3):
        report(k, 3)
    assert seen == [(1, 7), (4, 7), (7, 7)]  # the smallest chunks first: never ahead
    assert chunk_progress(None, [[0]]) is None


def test_a_gif_counts_its_frames_before_the_file_is_written(tmp_path):
    from ffct.simulation.scenarios import run_scenario
    from ffct.viz import animate
    from ffct.viz.video import frame_count

    log = run_scenario("endpoint", "planar-two-arm", "simplified", 1.0).log
    out = tmp_path / "run.gif"
    written_at_end = []

    def progress(done: int, total: int) -> None:
        seen.append((done, total))
        if done == total:
            written_at_end.append(out.exists())
    seen: list[tuple[int, int]] = []
    animate(log, out, fps=8.0, size_px=96, progress=progress)
    n = frame_count(log, 8.0)
    assert seen == [(k, n) for k in range(n + 1)] and n > 5
    assert written_at_end == [False] and out.exists()


def test_one_bar_counts_the_simulated_time_of_several_runs():
    from ffct.simulation.scenarios import run_scenario

    term = FakeTerminal()
    with bar(2 * 0.5, "closed-loop runs", unit="s", stream=term) as b:
        p = time_progress(b)
        for controller in ("full", "simplified"):
            run_scenario("endpoint", "planar-two-arm", controller, 0.5, progress=p)
        assert b.n == pytest.approx(1.0)
        drawn = term.getvalue()
    counts = drawn_counts(drawn)
    assert counts[-1] == (1.0, 1.0) and any(0.4 < n < 0.6 for n, _ in counts)
    assert [n for n, _ in counts] == sorted(n for n, _ in counts)
    assert "0.5/1.0 s" in drawn  # seconds to one decimal, not 0.49999999


def test_the_simulator_reports_the_time_reached_up_to_the_duration():
    from ffct.simulation.scenarios import run_scenario

    times: list[float] = []
    run_scenario("endpoint", "planar-two-arm", "simplified", 0.5, progress=times.append)
    assert times == sorted(times) and times[-1] == pytest.approx(0.5)
    assert times[0] == pytest.approx(1 / 60)


def test_a_terminal_that_reports_no_width_still_gets_a_bar():
    import fcntl
    import struct
    import termios

    master, slave = os.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", 0, 0, 0, 0))  # as `script`
    with os.fdopen(slave, "w") as stream:
        with bar(3, "steps", stream=stream) as b:
            b.update(3)
            b.refresh()
            stream.flush()
            text, deadline = "", time.monotonic() + 5.0
            while "3/3" not in text and time.monotonic() < deadline:  # tqdm may draw nothing
                if select.select([master], [], [], 0.1)[0]:
                    text += os.read(master, 65536).decode()
    os.close(master)
    assert "3/3" in text and "steps" in text


@pytest.mark.parametrize("quiet", [False, True])
def test_the_sweep_command_draws_points_and_files_unless_quiet(tmp_path, monkeypatch, capsys,
                                                               quiet):
    term = FakeTerminal()
    monkeypatch.setattr("sys.stderr", term)
    argv = ["sweep", "planar-two-arm", "--points", "5", "--out", str(tmp_path)]
    assert main(argv + ["--quiet"] * quiet) == 0
    text = term.getvalue()
    if quiet:
        assert text == ""
    else:
        assert "body sweep" in text and "5/5" in text and "point" in text
        assert "writing" in text and "3/3" in text  # the CSV and one plot per endpoint
    assert "0chunk" not in text


@pytest.mark.parametrize("quiet", [False, True])
def test_the_animate_command_counts_frames_unless_quiet(tmp_path, monkeypatch, quiet):
    from ffct.simulation.scenarios import run_scenario
    from ffct.viz.video import frame_count

    log = run_scenario("endpoint", "planar-two-arm", "simplified", 1.0).log
    log.save_npz(tmp_path / "log.npz")
    term = FakeTerminal()
    monkeypatch.setattr("sys.stderr", term)
    argv = ["animate", str(tmp_path / "log.npz"), "--out", str(tmp_path / "a.gif"),
            "--fps", "6", "--size", "96"]
    assert main(argv + ["--quiet"] * quiet) == 0
    text = term.getvalue()
    n = frame_count(log, 6.0)
    if quiet:
        assert text == ""
    else:
        counts = drawn_counts(text)
        assert counts[-1] == (n, n) and [c for c, _ in counts] == sorted(c for c, _ in counts)
        assert "frame" in text


def test_reproduce_draws_a_bar_per_phase_and_quiet_silences_it(tmp_path, monkeypatch):
    term = FakeTerminal()
    monkeypatch.setattr("sys.stderr", term)
    argv = ["reproduce", "--fast", "--section", "body-sweep", "--out", str(tmp_path / "a")]
    assert main(argv) == 0
    text = term.getvalue()
    assert "reproduce" in text and "body sweep" in text and "13/13" in text
    term = FakeTerminal()
    monkeypatch.setattr("sys.stderr", term)
    assert main([*argv[:-1], str(tmp_path / "b"), "--quiet"]) == 0
    assert term.getvalue() == ""
