"""Logs on disk: an untrusted ``.npz`` is refused in one line; long runs in bounded memory.

A log file is read as untrusted input: nothing is unpickled, no array is allocated
before its declared size is checked against the file, and names, dtypes, shapes and
values are checked before a :class:`SimulationLog` is built. Long runs are recorded
without a Python object per sample and spooled to disk beyond
:data:`~ffct.simulation.log.SPOOL_BYTES`.
"""

from __future__ import annotations

import functools
import io
import pickle
import zipfile

import numpy as np
import pytest

from ffct.cli import main
from ffct.errors import ConfigurationError, LogFileError
from ffct.simulation import log as log_module
from ffct.simulation.log import LogRecorder, SimulationLog
from ffct.simulation.scenarios import base as scenario_base
from ffct.simulation.scenarios import run_scenario


@pytest.fixture(scope="module")
def run():
    return run_scenario("endpoint", "planar-two-arm", "simplified", 0.5)


@pytest.fixture(scope="module")
def arrays(run, tmp_path_factory):
    """The arrays of a genuine log file, by name."""
    path = run.log.save_npz(tmp_path_factory.mktemp("log") / "log.npz")
    with np.load(path) as z:
        return {k: z[k] for k in z.files}


def write_npz(path, arrays):
    np.savez(path, **arrays)
    return path


def refused(capsys, path, message):
    """``SimulationLog.load_npz`` and ``ffct animate`` both refuse ``path`` with ``message``."""
    with pytest.raises(LogFileError, match=message) as caught:
        SimulationLog.load_npz(path)
    assert len(str(caught.value).splitlines()) == 1
    assert main(["animate", str(path), "--out", str(path.with_suffix(".gif"))]) == 2
    err = capsys.readouterr().err
    assert err == f"ffct animate: error: {caught.value}\n"
    assert not path.with_suffix(".gif").exists()


def test_a_genuine_log_round_trips(run, tmp_path):
    back = SimulationLog.load_npz(run.log.save_npz(tmp_path / "log.npz"))
    for key in ("t", "q", "v", "tau", "tau_commanded", "position", "reference_position",
                "momentum", "energy", "work"):
        np.testing.assert_array_equal(getattr(back, key), getattr(run.log, key))
    assert back.labels == run.log.labels


def pickled_member(path, name="q"):
    """An .npz whose ``name`` member is an object array (np.save with allow_pickle)."""
    buf = io.BytesIO()
    np.save(buf, np.array([{"evil": 1}, None], dtype=object), allow_pickle=True)
    with zipfile.ZipFile(path, "w") as z:
        z.writestr(f"{name}.npy", buf.getvalue())
    return path


def huge_member(path, arrays):
    """A genuine log whose ``q`` header declares 10^12 samples over a few bytes of data."""
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, {"descr": "<f8", "fortran_order": False,
                                               "shape": (10**12, 8)})
    with zipfile.ZipFile(path, "w") as z:
        for k, a in arrays.items():
            if k != "q":
                member = io.BytesIO()
                np.save(member, a)
                z.writestr(f"{k}.npy", member.getvalue())
        z.writestr("q.npy", buf.getvalue() + b"\0" * 64)
    return path


class Evil:
    def __reduce__(self):
        return (print, ("pickled code ran",))


@pytest.mark.parametrize("case, message", [
    ("text", "not an .npz archive"),
    ("csv", "not an .npz archive .*CSV logs cannot be read back"),
    ("empty", "not an .npz archive"),
    ("npy", "not an .npz archive"),
    ("pickle", "not an .npz archive"),
    ("truncated", r"a truncated or damaged \.npz archive"),
    ("object array", r"array 'q' holds Python objects \(object\); ffct never unpickles a file"),
    ("huge shape", r"array 'q' declares shape \(1000000000000, 8\) of float64 \(58.2 TiB\) but "
                   r"the file holds"),
    ("missing", r"missing arrays \['v'\]"),
    ("unknown", r"unknown arrays \['extra'\]"),
    ("wrong shape", r"'v' must have 2 dimensions and \d+ samples \(as 't'\), got shape \(3,\)"),
    ("wrong samples", r"'position' must have samples of shape \(2, 3\) \(2 labels\), got \(3, 3\)"),
    ("complex", r"'q' must hold real numbers, got complex128"),
    ("strings", r"'q' must hold real numbers, got <U"),
    ("nan", r"'q' is not finite at sample 3 \(t = 0.05 s\)"),
    ("time", r"'t' must increase from sample to sample"),
    ("labels", r"'labels' must be a 1-D array of strings, got float64"),
    ("meta", r"'meta' must be one string, got <U\d+ of shape \(2,\)"),
])
def test_a_file_that_is_not_a_log_is_refused_in_one_line(capsys, tmp_path, run, arrays, case,
                                                         message):
    path = tmp_path / "bad.npz"
    bad = dict(arrays)
    if case == "text":
        path.write_text("hello\n")
    elif case == "csv":
        run.log.save_csv(path)
    elif case == "empty":
        path.write_bytes(b"")
    elif case == "npy":
        np.save(path.with_suffix(".npy"), arrays["q"])
        path.write_bytes(path.with_suffix(".npy").read_bytes())
    elif case == "pickle":
        path.write_bytes(pickle.dumps(Evil()))
    elif case == "truncated":
        data = run.log.save_npz(tmp_path / "good.npz").read_bytes()
        path.write_bytes(data[: len(data) // 2])
    elif case == "object array":
        pickled_member(path)
    elif case == "huge shape":
        huge_member(path, arrays)
    else:
        if case == "missing":
            del bad["v"]
        elif case == "unknown":
            bad["extra"] = np.zeros(3)
        elif case == "wrong shape":
            bad["v"] = np.zeros(3)
        elif case == "wrong samples":
            bad["position"] = np.zeros((len(arrays["t"]), 3, 3))
        elif case == "complex":
            bad["q"] = arrays["q"] + 0j
        elif case == "strings":
            bad["q"] = arrays["q"].astype(str)
        elif case == "nan":
            bad["q"] = arrays["q"].copy()
            bad["q"][3, 2] = np.nan
        elif case == "time":
            bad["t"] = arrays["t"][::-1].copy()
        elif case == "labels":
            bad["labels"] = np.zeros(2)
        elif case == "meta":
            bad["meta"] = np.array(["a", "b"])
        write_npz(path, bad)
    refused(capsys, path, message)
    assert "pickled code ran" not in capsys.readouterr().out


def test_no_reference_and_a_diverged_runs_torques_may_be_nan(arrays, tmp_path):
    ok = dict(arrays)
    ok["reference_rotation"] = np.full_like(arrays["reference_rotation"], np.nan)
    ok["tau"] = arrays["tau"].copy()
    ok["tau"][-1] = np.nan
    log = SimulationLog.load_npz(write_npz(tmp_path / "ok.npz", ok))
    assert np.isnan(log.tau[-1]).all()


def test_the_one_np_load_refuses_pickles(tmp_path, monkeypatch):
    """Even past the header checks, np.load is called with allow_pickle=False."""
    calls = []
    real = np.load

    def spy(*args, **kwargs):
        calls.append(kwargs.get("allow_pickle"))
        return real(*args, **kwargs)

    monkeypatch.setattr(log_module.np, "load", spy)
    path = pickled_member(tmp_path / "p.npz")
    monkeypatch.setattr(log_module, "_declared_arrays",
                        lambda path, archive: dict.fromkeys([*log_module._SAMPLE_NDIM, "labels",
                                                             "meta"], ((), None)))
    with pytest.raises(LogFileError, match="damaged"):
        SimulationLog.load_npz(path)
    assert calls == [False]


# ----------------------------------------------------------------- recording
def test_a_spooled_log_is_the_same_log(monkeypatch, tmp_path):
    """Spooled to disk (every run, here) and memory-mapped: equal arrays, files and metrics.

    A spooled log is recorded by the Python loop (the compiled one keeps its log in
    memory), so the run it is compared with is the Python loop's too.
    """
    monkeypatch.setattr(scenario_base, "Simulator",
                        functools.partial(scenario_base.Simulator, backend="python"))
    run = run_scenario("endpoint", "planar-two-arm", "simplified", 0.5)
    monkeypatch.setattr(log_module, "SPOOL_BYTES", 0)
    monkeypatch.setattr(log_module, "SPOOL_CHUNK", 7)  # several flushes and a partial one
    spooled = run_scenario("endpoint", "planar-two-arm", "simplified", 0.5)
    assert spooled.log.meta["loop"] == run.log.meta["loop"] == "python"
    assert isinstance(spooled.log.q, np.memmap) and not spooled.log.q.flags.writeable
    for key in ("t", "q", "v", "tau", "tau_commanded", "position", "rotation",
                "reference_position", "reference_rotation", "body_position", "body_rotation",
                "momentum", "energy", "work"):
        np.testing.assert_array_equal(getattr(spooled.log, key), getattr(run.log, key), key)
    assert spooled.metrics.position == run.metrics.position
    spooled.log.release()
    np.testing.assert_array_equal(spooled.log.q, run.log.q)  # the pages come back from disk
    a = spooled.log.save_csv(tmp_path / "a.csv").read_text()
    assert a == run.log.save_csv(tmp_path / "b.csv").read_text()
    back = SimulationLog.load_npz(spooled.log.save_npz(tmp_path / "a.npz"))
    np.testing.assert_array_equal(back.v, run.log.v)


def test_a_log_over_64_mib_is_spooled_and_a_smaller_one_is_not():
    shapes = {"t": (), "q": (8,)}  # 72 bytes per sample
    assert log_module.SPOOL_BYTES == 64 << 20
    below = LogRecorder((64 << 20) // 72, shapes)
    above = LogRecorder((64 << 20) // 72 + 1, shapes)
    assert not below.spooled and above.spooled
    for i in range(3):
        above.append(t=float(i), q=np.full(8, i))
    arrays = above.arrays()
    assert arrays["t"].tolist() == [0.0, 1.0, 2.0] and arrays["q"][2].tolist() == [2.0] * 8


def test_csv_is_written_in_chunks_with_the_same_text(monkeypatch, run, tmp_path):
    whole = run.log.save_csv(tmp_path / "whole.csv").read_text()
    monkeypatch.setattr(log_module, "CSV_CHUNK_ROWS", 4)
    assert run.log.save_csv(tmp_path / "chunks.csv").read_text() == whole
    assert len(whole.splitlines()) == 1 + run.log.t.size


def test_log_every_keeps_every_nth_sample_and_the_last(run):
    from ffct.simulation.simulator import SimulationSettings

    every = run_scenario("endpoint", "planar-two-arm", "simplified", 0.5,
                         settings=SimulationSettings(log_every=7))
    assert every.log.t.size == 30 // 7 + 2
    np.testing.assert_array_equal(every.log.t, run.log.t[[*range(0, 31, 7), 30]])
    np.testing.assert_array_equal(every.log.q, run.log.q[[*range(0, 31, 7), 30]])
    with pytest.raises(ConfigurationError, match="log_every: must be an integer >= 1, got 0"):
        SimulationSettings(log_every=0)


def test_a_log_that_would_not_fit_in_memory_is_refused_before_the_run(monkeypatch):
    from ffct.simulation.simulator import SimulationSettings

    monkeypatch.setattr(log_module, "available_memory", lambda: 1 << 30)
    monkeypatch.setattr(LogRecorder, "_spool_file", staticmethod(lambda need: None))
    with pytest.raises(ConfigurationError, match=r"SimulationSettings.duration: a 1e\+07 s run "
                       r"at 60 Hz logs 6e\+08 samples of 496 bytes, 277 GiB, more than the 1 "
                       r"GiB of memory available; shorten it, or log every N-th sample"):
        run_scenario("endpoint", "planar-two-arm", "simplified", 1e7,
                     settings=SimulationSettings())


def test_a_long_curve_is_thinned_for_its_figure_keeping_every_peak():
    from ffct.simulation import plots

    t = np.arange(216_001) / 60.0  # an hour at 60 Hz
    y = np.sin(t)
    y[123_457] = 5.0  # a one-sample spike
    y[200_000] = -7.0
    y[50_000:50_100] = np.nan  # no reference there
    tt, yy = plots._thin(t, y)
    assert len(tt) <= plots.MAX_PLOT_POINTS and np.all(np.diff(tt) > 0)
    assert np.nanmax(yy) == 5.0 and np.nanmin(yy) == -7.0
    assert tt[0] == t[0] and tt[-1] == t[-1]
    short = np.arange(100.0)
    assert plots._thin(short, short)[0] is short
    path = plots._thin_path(np.column_stack([t, y]))
    assert len(path) <= plots.MAX_PLOT_POINTS + 1 and path[-1, 0] == t[-1]
