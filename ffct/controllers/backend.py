"""The controllers' two backends: the Python reference and the compiled step.

:class:`NativeBackend` is the part of :class:`~ffct.controllers.base.Controller` that
plugs in the compiled step (:mod:`ffct._native`): it chooses the backend when the
controller is built (``backend="auto"``: the compiled step when the extension is
available and the controller is made only of what it knows, else the Python
reference), runs :meth:`~ffct.controllers.base.Controller.compute` on it, and rebuilds
it when a pickled controller is loaded in another process. The compiled step computes
the same numbers as the reference (``tests/test_native_equality.py``); input errors,
singular configurations and their messages are the reference's, diagnosed by the
controller's own checks.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ffct.errors import ConfigurationError

__all__ = ["NativeBackend"]


class NativeBackend:
    """The backend of a controller (mixed into the Controller base).

    Attributes:
        backend: The backend that runs ``compute``: "native" or "python".
    """

    backend: str = "python"
    _step: Any = None

    def _attach_backend(self, backend: str) -> None:
        """Choose the backend; the first controller built loads the extension (or warns)."""
        self.backend, self._step = "python", None
        if backend != "python":
            from ffct import _native

            self.backend, self._step = _native.attach(self, backend)

    def __getstate__(self) -> dict:
        state = self.__dict__.copy()
        state["_step"] = None  # rebuilt where the controller is unpickled
        state.pop("_thread_steps", None)  # compute_many's copies of the step
        state.pop("_watch_step", None)  # the compiled loop's condition-estimating step
        return state

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        if self.backend == "native":  # the Python path if that process has no compiled step
            self._attach_backend("auto")

    def _compute_native(self: Any, q: object, v: object, a: np.ndarray, inputs: dict) -> Any:
        """``compute`` on the compiled step: the same numbers in one C++ call."""
        try:
            out = self._step(q, v, a, self._native_extra(inputs))
        except (ValueError, TypeError) as exc:  # sizes or types: the controller says which
            self._diagnose(q, v, a, inputs)
            raise ConfigurationError("inputs", str(exc).splitlines()[0]) from None
        self.last_condition = cond = out[2]
        if not cond <= self.cond_limit:
            self._condition_failed(cond, q, v, a, inputs)
        return self._finish_native(out)

    def _native_extra(self: Any, inputs: dict) -> np.ndarray | None:
        """The compiled step's extra input: the momentum rate, or the body acceleration."""
        if not inputs:
            return None
        if self.momentum_rows:
            rate = inputs.get("momentum_rate")
            return None if rate is None else self._momentum_rate(rate)
        accel = inputs.get("body_accel")
        return None if accel is None else self._checked_body_accel(accel)
