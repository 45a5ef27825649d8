"""The record of a closed-loop run: :class:`SimulationLog`, with ``.npz`` and CSV files.

A run's samples go into a :class:`LogRecorder`, preallocated (no Python object per
sample: 8 bytes per logged number); a log larger than :data:`SPOOL_BYTES` is written
to an unlinked temporary file as the run goes and its arrays are memory-mapped
from it, so a long run holds in memory only the pages being read
(:meth:`SimulationLog.release` drops them; the file writers and
:func:`~ffct.simulation.metrics.compute_metrics` do after reading). ``.npz`` files are read back by
:meth:`SimulationLog.load_npz`, which treats them as untrusted: no pickles, every
array's declared size checked against the file before it is read, names, dtypes,
shapes and finiteness checked before a log is built.
"""

from __future__ import annotations

import contextlib
import csv
import json
import math
import mmap
import os
import shutil
import tempfile
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ffct.errors import ConfigurationError, LogFileError

#: Rows of a CSV file built in memory at a time.
CSV_CHUNK_ROWS = 4096
#: A log larger than this [bytes] is spooled to a temporary file and memory-mapped.
SPOOL_BYTES = 64 << 20
#: Samples a spooling recorder buffers in memory between writes.
SPOOL_CHUNK = 4096


@dataclass(frozen=True)
class SimulationLog:
    """Everything a run recorded, at the control instants.

    Shapes: N samples, k monitors. Rotations are rotation vectors (world axes) [rad].

    Attributes:
        t: Time [s], (N,).
        q: Configuration, (N, nq).
        v: Velocity, (N, nv).
        tau: Applied joint torques (after delay and saturation), (N, n_joints).
        position: Monitored frame positions [m], (N, k, 3).
        rotation: Monitored frame orientations, (N, k, 3).
        reference_position: Reference positions [m], (N, k, 3) (NaN: no reference).
        reference_rotation: Reference orientations, (N, k, 3) (NaN: none).
        body_position: Body origin [m], (N, 3).
        body_rotation: Body orientation, (N, 3).
        momentum: Linear and angular momentum about the centre of mass, world axes,
            (N, 6).
        energy: Kinetic energy [J], (N,).
        work: Actuator work done so far [J], (N,).
        labels: Monitor labels.
        meta: Run description (robot, scenario, controller, imperfections, timing).
        tau_commanded: Torques sent to the actuators before saturation (after the
            delay), (N, n_joints); equal to ``tau`` where no actuator saturated.
            ``None`` in logs written before it was recorded.
        robot_recipe: How to build the robot the run was recorded on again
            (:meth:`ffct.robot.recipe.RobotRecipe.to_dict`, JSON values), so the log
            can be drawn without naming its robot; ``None`` if not known.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    position: np.ndarray
    rotation: np.ndarray
    reference_position: np.ndarray
    reference_rotation: np.ndarray
    body_position: np.ndarray
    body_rotation: np.ndarray
    momentum: np.ndarray
    energy: np.ndarray
    work: np.ndarray
    labels: tuple[str, ...]
    meta: dict[str, object] = field(default_factory=dict)
    tau_commanded: np.ndarray | None = None
    robot_recipe: dict[str, object] | None = None

    @property
    def position_error(self) -> np.ndarray:
        """Actual minus reference position [m], (N, k, 3)."""
        return self.position - self.reference_position

    @property
    def rotation_error(self) -> np.ndarray:
        """Orientation error ``log3(R R_ref^T)`` [rad], (N, k, 3) (NaN without reference)."""
        out = np.full_like(self.rotation, np.nan)
        for i in range(self.t.size):
            for j in range(len(self.labels)):
                ref = self.reference_rotation[i, j]
                if np.all(np.isfinite(ref)):
                    out[i, j] = pin.log3(pin.exp3(self.rotation[i, j]) @ pin.exp3(ref).T)
        return out

    def release(self) -> None:
        """Drop the memory-mapped pages of a spooled log from memory (they stay on disk).

        The arrays keep their values (a later read maps the pages back in); a log held
        in memory is not changed.
        """
        for key in self.__dataclass_fields__:
            _release(getattr(self, key))

    def save_npz(self, path: str | Path) -> Path:
        """Save every array, the labels, the metadata and the robot recipe to ``.npz``.

        The metadata and the recipe are JSON text (0-d string arrays), so the file
        loads with ``allow_pickle=False``. The same file as ``np.savez_compressed``
        writes, one array at a time.
        """
        path = Path(path)
        arrays = {"labels": np.array(self.labels),
                  "meta": np.array(json.dumps(self.meta, default=str))}
        if self.robot_recipe is not None:
            arrays["robot_recipe"] = np.array(json.dumps(self.robot_recipe))
        arrays.update({k: getattr(self, k) for k in self.__dataclass_fields__
                       if isinstance(getattr(self, k), np.ndarray)})
        with zipfile.ZipFile(path, "w", compression=zipfile.ZIP_DEFLATED,
                             allowZip64=True) as archive:
            for key, array in arrays.items():
                with archive.open(f"{key}.npy", "w", force_zip64=True) as f:
                    np.lib.format.write_array(f, np.asanyarray(array), allow_pickle=False)
                _release(array)
        return path

    def save_csv(self, path: str | Path) -> Path:
        """Save a flat CSV: one row per sample, named columns with units."""
        path = Path(path)
        cols: list[tuple[str, np.ndarray]] = [("t [s]", self.t)]
        for j, label in enumerate(self.labels):
            key = label.replace(" ", "_")
            for a, axis in enumerate("xyz"):
                cols.append((f"{key}_{axis} [m]", self.position[:, j, a]))
                cols.append((f"{key}_ref_{axis} [m]", self.reference_position[:, j, a]))
            for a, axis in enumerate("xyz"):
                cols.append((f"{key}_rot_{axis} [rad]", self.rotation[:, j, a]))
        for a, axis in enumerate("xyz"):
            cols.append((f"body_{axis} [m]", self.body_position[:, a]))
        for a, axis in enumerate("xyz"):
            cols.append((f"body_rot_{axis} [rad]", self.body_rotation[:, a]))
        for a, name in enumerate(("px", "py", "pz", "lx", "ly", "lz")):
            unit = "kg m/s" if a < 3 else "kg m^2/s"
            cols.append((f"momentum_{name} [{unit}]", self.momentum[:, a]))
        cols.append(("kinetic_energy [J]", self.energy))
        cols.append(("work [J]", self.work))
        for i in range(self.q.shape[1]):
            cols.append((f"q{i}", self.q[:, i]))
        for i in range(self.v.shape[1]):
            cols.append((f"v{i}", self.v[:, i]))
        for i in range(self.tau.shape[1]):
            cols.append((f"tau{i} [N m]", self.tau[:, i]))
        if self.tau_commanded is not None:
            for i in range(self.tau_commanded.shape[1]):
                cols.append((f"tau_commanded{i} [N m]", self.tau_commanded[:, i]))
        with path.open("w", newline="") as f:
            w = csv.writer(f)
            w.writerow([c[0] for c in cols])
            for start in range(0, self.t.size, CSV_CHUNK_ROWS):  # bounded memory
                rows = slice(start, start + CSV_CHUNK_ROWS)
                w.writerows(np.column_stack([c[1][rows] for c in cols]).tolist())
                self.release()
        return path

    @classmethod
    def load_npz(cls, path: str | Path) -> SimulationLog:
        """Read a log written by :meth:`save_npz`, refusing anything else.

        The metadata comes back as the dict it was (JSON: values that are not numbers,
        strings, lists or dicts come back as their text); a file written by ffct 0.1,
        whose metadata was a ``repr``, gives ``{"text": <that repr>}``. The robot
        recipe comes back as its dict (``None`` in a log written without one).

        Raises:
            LogFileError: Not a ``.npz`` archive (a text or CSV file, a truncated
                file), an array of Python objects (never unpickled), an array whose
                declared size the file does not hold or that would not fit in memory,
                missing or unknown arrays, wrong dtypes or shapes, non-finite values
                where a run has none, times that do not increase.
        """
        path = Path(path)
        arrays = _read_npz(path)
        meta_array, labels = arrays.pop("meta"), arrays.pop("labels")
        recipe = None
        if "robot_recipe" in arrays:
            try:
                recipe = json.loads(str(arrays.pop("robot_recipe")))
            except ValueError:
                recipe = None
            if not isinstance(recipe, dict):
                raise LogFileError(str(path), "its 'robot_recipe' is not a JSON object")
        text = str(meta_array)
        try:
            meta = json.loads(text)
        except ValueError:
            meta = {"text": text}
        if not isinstance(meta, dict):
            meta = {"text": text}
        return cls(labels=tuple(str(s) for s in labels), meta=meta, robot_recipe=recipe,
                   **arrays)


# ----------------------------------------------------------------- recording
def available_memory() -> int | None:
    """Bytes of memory available to a new allocation (Linux ``MemAvailable``), or None."""
    try:
        with open("/proc/meminfo", encoding="ascii") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, AttributeError):
        return None


def format_bytes(n: float) -> str:
    """``n`` bytes as ``"1.5 GiB"``."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.3g} {unit}" if unit != "B" else f"{int(n)} B"
        n /= 1024
    return f"{n:.3g} PiB"  # pragma: no cover


def _release(array: object) -> None:
    """Drop the resident pages of a memory-mapped array (no-op for other arrays)."""
    mapping = getattr(array, "_mmap", None)
    if isinstance(array, np.memmap) and mapping is not None:
        with contextlib.suppress(ValueError, OSError):  # closed, or madvise unsupported
            mapping.madvise(mmap.MADV_DONTNEED)


class LogRecorder:
    """The samples of a run, in arrays allocated once for the whole run.

    A log of more than ``spool_bytes`` is spooled: samples are buffered
    :data:`SPOOL_CHUNK` at a time and written to an unlinked temporary file (in
    ``tempfile.gettempdir()``; nothing is left behind, however the process ends),
    whose regions :meth:`arrays` memory-maps read-only.

    Args:
        capacity: Most samples that will be appended.
        shapes: ``{field: shape of one sample}`` of the :class:`SimulationLog` arrays.
        what: The run, for the message when it would not fit.
        hint: What to do then.
        spool_bytes: Size above which the log is spooled to disk (default
            :data:`SPOOL_BYTES`).

    Raises:
        ConfigurationError: The log would need more memory (or, spooled, disk) than
            is available (found before anything is allocated).
    """

    def __init__(self, capacity: int, shapes: Mapping[str, tuple[int, ...]],
                 what: str = "the run", hint: str = "",
                 spool_bytes: int | None = None) -> None:
        self._shapes = {k: tuple(v) for k, v in shapes.items()}
        self._widths = {k: math.prod(v) for k, v in self._shapes.items()}
        per_sample = 8 * sum(self._widths.values())
        need = capacity * per_sample
        self.capacity, self.size = capacity, 0
        limit = SPOOL_BYTES if spool_bytes is None else spool_bytes
        self._file = self._spool_file(need) if need > limit else None
        if self._file is None:
            free = available_memory()
            if free is not None and need > free:
                raise ConfigurationError("SimulationSettings.duration",
                                         f"{what} logs {capacity:.4g} samples of {per_sample} "
                                         f"bytes, {format_bytes(need)}, more than the "
                                         f"{format_bytes(free)} of memory available"
                                         + (f"; {hint}" if hint else ""))
            self._arrays = {k: np.empty((capacity, *shape)) for k, shape in self._shapes.items()}
            return
        self._arrays = {k: np.empty((SPOOL_CHUNK, *shape)) for k, shape in self._shapes.items()}
        self._offsets, offset = {}, 0
        for key, width in self._widths.items():
            self._offsets[key] = offset
            offset += 8 * width * capacity
        self._written = 0

    @staticmethod
    def _spool_file(need: int) -> object | None:
        """An unlinked temporary file with room for ``need`` bytes, or None."""
        folder = tempfile.gettempdir()
        try:
            if shutil.disk_usage(folder).free < need + (256 << 20):
                return None
            return tempfile.TemporaryFile(prefix="ffct-log-", dir=folder)
        except OSError:
            return None

    @property
    def spooled(self) -> bool:
        """Whether the samples go to a temporary file."""
        return self._file is not None

    def append(self, **sample: object) -> None:
        """Record one sample (every field)."""
        i = self.size
        row = i - self._written if self._file is not None else i
        for key, value in sample.items():
            self._arrays[key][row] = value
        self.size = i + 1
        if self._file is not None and self.size - self._written == SPOOL_CHUNK:
            self._flush()

    def _flush(self) -> None:
        count = self.size - self._written
        fd = self._file.fileno()  # type: ignore[attr-defined]
        for key, buffer in self._arrays.items():
            offset = self._offsets[key] + 8 * self._widths[key] * self._written
            data = memoryview(np.ascontiguousarray(buffer[:count])).cast("B")
            while data:
                done = os.pwrite(fd, data, offset)
                data, offset = data[done:], offset + done
        self._written = self.size

    def arrays(self) -> dict[str, np.ndarray]:
        """The recorded samples, one array per field.

        In memory: views when the recorder is full, else copies of the filled part.
        Spooled: read-only memory maps of the temporary file.
        """
        n = self.size
        if self._file is None:
            return {k: a if n == self.capacity else a[:n].copy()
                    for k, a in self._arrays.items()}
        self._flush()
        if n == 0:
            return {k: np.empty((0, *shape)) for k, shape in self._shapes.items()}
        return {k: np.memmap(self._file, dtype=np.float64, mode="r", offset=self._offsets[k],
                             shape=(n, *shape))
                for k, shape in self._shapes.items()}


# ------------------------------------------------------------------- reading
# every array of a log and the number of dimensions of one sample (t: 0, q: 1, ...)
_SAMPLE_NDIM = {"t": 0, "q": 1, "v": 1, "tau": 1, "position": 2, "rotation": 2,
                "reference_position": 2, "reference_rotation": 2, "body_position": 1,
                "body_rotation": 1, "momentum": 1, "energy": 0, "work": 0}
_OPTIONAL = {"tau_commanded": 1}
_TEXT = ("labels", "meta", "robot_recipe")  # strings: labels 1-D, the others JSON 0-d
# NaN by design (no reference), or where a diverging run stopped (torques, energy)
_MAY_BE_NAN = {"reference_position", "reference_rotation", "tau", "tau_commanded",
               "momentum", "energy", "work"}


def _read_npz(path: Path) -> dict[str, np.ndarray]:
    """The arrays of a log file, checked before and after reading (see ``load_npz``)."""
    try:
        archive = zipfile.ZipFile(path)
    except zipfile.BadZipFile as exc:
        with contextlib.suppress(OSError), open(path, "rb") as f:
            if f.read(4) == b"PK\x03\x04":
                raise LogFileError(str(path), f"a truncated or damaged .npz archive ({exc})") \
                    from None
        raise LogFileError(str(path), "not an .npz archive (a log is the zip of arrays that "
                           "ffct simulate writes as log_*.npz; CSV logs cannot be read back)") \
            from None
    except OSError as exc:
        raise LogFileError(str(path), f"cannot be read ({exc.strerror or exc})") from None
    with archive:
        declared = _declared_arrays(path, archive)
    missing = sorted((set(_SAMPLE_NDIM) | {"labels", "meta"}) - set(declared))
    unknown = sorted(set(declared) - set(_SAMPLE_NDIM) - set(_OPTIONAL) - set(_TEXT))
    if missing or unknown:
        raise LogFileError(str(path), ", ".join(
            ([f"missing arrays {missing}"] if missing else [])
            + ([f"unknown arrays {unknown}"] if unknown else [])))
    try:
        with np.load(path, allow_pickle=False) as z:
            arrays = {k: z[k] for k in declared}
    except (ValueError, OSError, EOFError, zipfile.BadZipFile, KeyError) as exc:
        raise LogFileError(str(path), f"damaged ({' '.join(str(exc).split())})") from None
    _check_arrays(path, arrays)
    return arrays


def _declared_arrays(path: Path, archive: zipfile.ZipFile) -> dict[str, tuple]:
    """Each member's declared shape and dtype, read from its header: nothing allocated."""
    declared: dict[str, tuple] = {}
    total = 0
    for info in archive.infolist():
        if not info.filename.endswith(".npy"):
            raise LogFileError(str(path), f"member '{info.filename}' is not an array (.npy)")
        key = info.filename[:-4]
        try:
            with archive.open(info) as f:
                version = np.lib.format.read_magic(f)
                reader = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                          else np.lib.format.read_array_header_2_0)
                shape, _, dtype = reader(f)
        except (ValueError, OSError, EOFError, zipfile.BadZipFile) as exc:
            raise LogFileError(str(path), f"array '{key}' is damaged "
                               f"({' '.join(str(exc).split())})") from None
        if dtype.hasobject:
            raise LogFileError(str(path), f"array '{key}' holds Python objects ({dtype}); "
                               "ffct never unpickles a file")
        nbytes = math.prod(shape) * dtype.itemsize
        if nbytes > info.file_size:
            raise LogFileError(str(path), f"array '{key}' declares shape {shape} of {dtype} "
                               f"({format_bytes(nbytes)}) but the file holds "
                               f"{format_bytes(info.file_size)} for it")
        total += nbytes
        declared[key] = (shape, dtype)
    free = available_memory()
    if free is not None and total > free:
        raise LogFileError(str(path), f"its arrays need {format_bytes(total)}, more than the "
                           f"{format_bytes(free)} of memory available")
    return declared


def _check_arrays(path: Path, arrays: Mapping[str, np.ndarray]) -> None:
    """Dtypes, shapes and finite values of a log's arrays."""
    def bad(reason: str) -> LogFileError:
        return LogFileError(str(path), reason)

    labels = arrays["labels"]
    if labels.dtype.kind != "U" or labels.ndim != 1:
        raise bad(f"'labels' must be a 1-D array of strings, got {labels.dtype} of shape "
                  f"{labels.shape}")
    for key in ("meta", "robot_recipe"):
        text = arrays.get(key)
        if text is not None and (text.dtype.kind != "U" or text.ndim != 0):
            raise bad(f"'{key}' must be one string, got {text.dtype} of shape {text.shape}")
    t = arrays["t"]
    if t.ndim != 1 or t.size < 1:
        raise bad(f"'t' must be a 1-D array of times, got shape {t.shape}")
    n, k = t.size, labels.size
    for key, nd in {**_SAMPLE_NDIM, **{o: d for o, d in _OPTIONAL.items() if o in arrays}}.items():
        a = arrays[key]
        if a.dtype.kind not in "fiu":
            raise bad(f"'{key}' must hold real numbers, got {a.dtype}")
        if a.ndim != nd + 1 or a.shape[0] != n:
            raise bad(f"'{key}' must have {nd + 1} dimensions and {n} samples (as 't'), got "
                      f"shape {a.shape}")
        expected = {"position": (k, 3), "rotation": (k, 3), "reference_position": (k, 3),
                    "reference_rotation": (k, 3), "body_position": (3,),
                    "body_rotation": (3,), "momentum": (6,)}.get(key)
        if expected is not None and a.shape[1:] != expected:
            raise bad(f"'{key}' must have samples of shape {expected} ({k} labels), got "
                      f"{a.shape[1:]}")
        if key not in _MAY_BE_NAN and not np.all(np.isfinite(a)):
            where = int(np.flatnonzero(~np.all(np.isfinite(a.reshape(n, -1)), axis=1))[0])
            raise bad(f"'{key}' is not finite at sample {where} (t = {t[where]:g} s)")
    if "tau_commanded" in arrays and arrays["tau_commanded"].shape != arrays["tau"].shape:
        raise bad(f"'tau_commanded' must have the shape of 'tau' {arrays['tau'].shape}, got "
                  f"{arrays['tau_commanded'].shape}")
    if n > 1 and not np.all(np.diff(t) > 0):
        raise bad("'t' must increase from sample to sample")
