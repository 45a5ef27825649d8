"""The result of a mass sweep: ``T`` and ``f_NL`` per point, its views and its CSV form."""

from __future__ import annotations

import csv
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ffct.errors import AnalysisError, ConfigurationError, SweepFileError

__all__ = ["SweepResult"]


@dataclass(frozen=True, eq=False)
class SweepResult:
    """``T`` and ``f_NL`` over mass factors (and configurations): one row per point.

    Attributes:
        parameter: The scaled mass group (:data:`ffct.analysis.sweeps.PARAMETERS`), or
            ``"configuration"``.
        factors: Mass factor of each point, (n,).
        config_index: Configuration of each point (index into ``configurations``), (n,).
        T: Transformation matrices, (n, m, m); NaN at singular configurations.
        f_nl: Unmodelled terms, (n, m) [m/s^2, rad/s^2].
        labels: Row labels (``frame.axis``), m.
        configurations: The configurations, (k, nq).
        config_labels: Their labels, k.
        robot: Robot name.
        controller: Controller name.
        nominal: The nominal factor (1: the robot as built).
        description: Free text (conventions), kept in the CSV header.
    """

    parameter: str
    factors: np.ndarray
    config_index: np.ndarray
    T: np.ndarray
    f_nl: np.ndarray
    labels: tuple[str, ...]
    configurations: np.ndarray
    config_labels: tuple[str, ...]
    robot: str = ""
    controller: str = ""
    nominal: float = 1.0
    description: str = ""

    def __post_init__(self) -> None:
        """Store read-only arrays and check their shapes agree."""
        n, m = len(self.factors), len(self.labels)
        for name, dtype in (("factors", float), ("config_index", np.int64), ("T", float),
                            ("f_nl", float), ("configurations", float)):
            arr = np.array(getattr(self, name), dtype=dtype)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        if (self.T.shape != (n, m, m) or self.f_nl.shape != (n, m)
                or self.config_index.shape != (n,)
                or len(self.config_labels) != self.configurations.shape[0]):
            raise AnalysisError(f"inconsistent sweep arrays: {n} factors, {m} labels, T "
                                f"{self.T.shape}, f_nl {self.f_nl.shape}, "
                                f"{len(self.config_labels)} configuration labels for "
                                f"{self.configurations.shape[0]} configurations")

    def __len__(self) -> int:
        return len(self.factors)

    # ------------------------------------------------------------------ derived columns
    @property
    def deviation(self) -> np.ndarray:
        """``T - I`` at every point, (n, m, m)."""
        return self.T - np.eye(len(self.labels))[None]

    @property
    def max_deviation(self) -> np.ndarray:
        """Largest ``|T - I|`` entry at each point, (n,) (NaN where singular)."""
        dev = np.abs(self.deviation).reshape(len(self), -1)
        out = np.full(len(self), np.nan)
        ok = np.all(np.isfinite(dev), axis=1)
        out[ok] = dev[ok].max(axis=1) if dev.shape[1] else 0.0
        return out

    def entry(self, row: int | str, col: int | str) -> np.ndarray:
        """``T[row, col]`` at every point, by index or label, (n,)."""
        i, j = self._index(row), self._index(col)
        return self.T[:, i, j].copy()

    def _index(self, key: int | str) -> int:
        if isinstance(key, str):
            if key not in self.labels:
                raise ConfigurationError("label", f"'{key}' is not a row; rows are: "
                                         f"{', '.join(self.labels)}")
            return self.labels.index(key)
        return int(key)

    # ------------------------------------------------------------------ subsets
    def select(self, frame: str) -> SweepResult:
        """The block of one task frame (e.g. the moved arm's 2 x 2 T)."""
        idx = [i for i, s in enumerate(self.labels) if s.split(".")[0] == frame]
        if not idx:
            frames = sorted({s.split(".")[0] for s in self.labels})
            raise ConfigurationError("frame", f"no task rows of '{frame}'; frames are: "
                                     f"{', '.join(frames)}")
        return self._replace(T=self.T[:, idx][:, :, idx], f_nl=self.f_nl[:, idx],
                             labels=tuple(self.labels[i] for i in idx))

    def at_config(self, index: int = 0) -> SweepResult:
        """The points at one configuration, sorted by factor."""
        rows = np.flatnonzero(self.config_index == index)
        rows = rows[np.argsort(self.factors[rows], kind="stable")]
        return self._rows(rows)

    def _rows(self, rows: np.ndarray) -> SweepResult:
        return self._replace(factors=self.factors[rows], config_index=self.config_index[rows],
                             T=self.T[rows], f_nl=self.f_nl[rows])

    def _replace(self, **changes: object) -> SweepResult:
        fields = {k: getattr(self, k) for k in self.__dataclass_fields__}
        fields.update(changes)
        return SweepResult(**fields)  # type: ignore[arg-type]

    def nominal_point(self, config: int = 0) -> int:
        """Index of the point nearest the nominal factor at a configuration."""
        rows = np.flatnonzero(self.config_index == config)
        if not rows.size:
            raise ConfigurationError("config", f"no points at configuration {config}")
        return int(rows[np.argmin(np.abs(np.log(self.factors[rows] / self.nominal)))])

    def within(self, tol: float, config: int = 0) -> tuple[float, float] | None:
        """The widest factor range around the nominal where ``max|T - I| <= tol``.

        Returns ``(low, high)`` (contiguous in the sampled factors, containing the
        nominal point), or ``None`` if the nominal point itself exceeds ``tol``.
        """
        sub = self.at_config(config)
        dev = sub.max_deviation
        k = sub.nominal_point(config)
        if not dev[k] <= tol:
            return None
        lo = hi = k
        while lo > 0 and dev[lo - 1] <= tol:
            lo -= 1
        while hi < len(sub) - 1 and dev[hi + 1] <= tol:
            hi += 1
        return float(sub.factors[lo]), float(sub.factors[hi])

    # ------------------------------------------------------------------ CSV
    def to_csv(self, path: str | Path) -> Path:
        """Write the table: ``#`` header lines (metadata), then one row per point.

        Columns: ``factor``, ``config``, ``T[row;col]`` for every entry (row-major),
        ``f_NL[row]``, ``max_deviation``. Floats are written exactly (17 digits).
        """
        out = Path(path)
        out.parent.mkdir(parents=True, exist_ok=True)
        with out.open("w", newline="", encoding="utf-8") as f:
            f.write("# ffct sweep\n")
            for key in ("parameter", "robot", "controller", "nominal", "description"):
                f.write(f"# {key}: {str(getattr(self, key)).replace(chr(10), ' ')}\n")
            f.write(f"# labels: {' '.join(self.labels)}\n")
            for i, (label, q) in enumerate(zip(self.config_labels, self.configurations,
                                               strict=True)):
                f.write(f"# configuration {i}: {label} | {' '.join(repr(float(x)) for x in q)}\n")
            writer = csv.writer(f)
            writer.writerow(["factor", "config"]
                            + [f"T[{a};{b}]" for a in self.labels for b in self.labels]
                            + [f"f_NL[{a}]" for a in self.labels] + ["max_deviation"])
            dev = self.max_deviation
            for k in range(len(self)):
                writer.writerow([repr(float(self.factors[k])), int(self.config_index[k])]
                                + [repr(float(x)) for x in self.T[k].ravel()]
                                + [repr(float(x)) for x in self.f_nl[k]]
                                + [repr(float(dev[k]))])
        return out

    @classmethod
    def from_csv(cls, path: str | Path) -> SweepResult:
        """Read a table written by :meth:`to_csv`.

        Raises:
            SweepFileError: Missing file, or not in the format :meth:`to_csv` writes.
        """
        p = Path(path)
        if not p.is_file():
            raise SweepFileError(str(path), "file not found")
        meta: dict[str, str] = {}
        configs: list[tuple[str, list[float]]] = []
        body: list[str] = []
        with p.open(encoding="utf-8") as f:
            first = f.readline()
            if first.strip() != "# ffct sweep":
                raise SweepFileError(str(path), "missing the '# ffct sweep' first line")
            for line in f:
                if line.startswith("# configuration "):
                    _, rest = line.split(":", 1)
                    label, values = rest.rsplit("|", 1)
                    configs.append((label.strip(), [float(x) for x in values.split()]))
                elif line.startswith("# "):
                    key, _, value = line[2:].partition(":")
                    meta[key.strip()] = value.strip()
                else:
                    body.append(line)
        try:
            labels = tuple(meta["labels"].split())
            rows = list(csv.reader(body))
            header, data = rows[0], [r for r in rows[1:] if r]
            m = len(labels)
            expected = 2 + m * m + m + 1
            if len(header) != expected or any(len(r) != expected for r in data):
                raise ValueError(f"expected {expected} columns for {m} labels")
            arr = np.array([[float(x) for x in r] for r in data]).reshape(len(data), expected)
            return cls(meta["parameter"], arr[:, 0], arr[:, 1].astype(np.int64),
                       arr[:, 2:2 + m * m].reshape(-1, m, m), arr[:, 2 + m * m:2 + m * m + m],
                       labels, np.array([q for _, q in configs]),
                       tuple(lbl for lbl, _ in configs), meta.get("robot", ""),
                       meta.get("controller", ""), float(meta.get("nominal", 1.0)),
                       meta.get("description", ""))
        except (KeyError, ValueError, IndexError) as exc:
            raise SweepFileError(str(path), f"malformed table ({exc})") from None
