"""A live viewer: a meshcat window in the browser that shows a run as it is computed.

:class:`LiveViewer` starts meshcat's server on localhost (a web page at
``http://127.0.0.1:7000/static/`` or the next free port, fed over ZeroMQ), draws the
robot with Pinocchio's ``MeshcatVisualizer`` and the geometry of
:func:`~ffct.viz.geometry.robot_geometry`, and sends a configuration whenever
:meth:`LiveViewer.show` is called: a simulation streams into it through its
observer (:meth:`LiveViewer.observer`, what ``ffct simulate --live`` passes to
:func:`~ffct.simulation.scenarios.run_scenario`), at most :attr:`LiveViewer.fps`
frames per second of wall time.

Where there is no display to open the page in (Linux without ``DISPLAY`` or
``WAYLAND_DISPLAY``), or the server cannot start (no free port), the viewer records
the frames instead and :meth:`LiveViewer.finish` writes them as a self-contained
HTML animation (:mod:`ffct.viz.html`); :attr:`LiveViewer.status` says which, in one
line. ``FFCT_LIVE=server`` forces the server (a browser on another machine, through
an SSH tunnel), ``FFCT_LIVE=html`` the file.

The ``viz`` extra installs meshcat (``pip install 'ffct[viz]'``).
"""

from __future__ import annotations

import contextlib
import io
import os
import sys
import tempfile
import time
import webbrowser
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ffct.errors import ConfigurationError, FfctError
from ffct.robot import Robot
from ffct.viz.geometry import RobotGeometry, robot_geometry
from ffct.viz.html import ROOT, _meshcat, scene_html

__all__ = ["LIVE_MODES", "LiveViewer", "display", "has_display"]

#: How a viewer shows frames: "auto" (the server if there is a display, else HTML),
#: "server" or "html".
LIVE_MODES = ("auto", "server", "html")


def has_display() -> bool:
    """Whether a browser window can open here (macOS and Windows: yes; else a display)."""
    if sys.platform in ("darwin", "win32"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


class LiveViewer:
    """Configurations of one robot shown in a meshcat window as they come (module docstring).

    Args:
        geometry: The robot and its visual geometry (or a robot: its geometry).
        mode: One of :data:`LIVE_MODES`; default ``$FFCT_LIVE``, else "auto".
        fps: Largest rate of frames sent to the window [1/s of wall time], and the
            frame rate of the HTML fallback [1/s of simulated time].
        open_browser: Open the page in the default browser (default: when there is a
            display).
        title: Caption of the HTML fallback.
        realtime: In server mode, let the runs shown through :meth:`observer` go no
            faster than real time (a simulation is often faster), so that the page
            can be watched; ``False`` shows them as fast as they are computed.

    Attributes:
        mode: "server" or "html", as decided.
        url: The page's address (server mode), else ``None``.
        status: One line saying where the frames go.
        sent: Frames sent to the server.
        last_sent: The configuration last sent, or ``None``.

    Raises:
        ConfigurationError: An unknown mode or a non-positive fps.
        FfctError: meshcat is missing.
    """

    def __init__(self, geometry: RobotGeometry | Robot, *, mode: str | None = None,
                 fps: float = 30.0, open_browser: bool | None = None, title: str = "",
                 realtime: bool = True) -> None:
        mode = mode or os.environ.get("FFCT_LIVE") or "auto"
        if mode not in LIVE_MODES:
            raise ConfigurationError("mode", f"unknown live mode '{mode}'; modes are: "
                                     f"{', '.join(LIVE_MODES)}")
        if not (isinstance(fps, (int, float)) and fps > 0):
            raise ConfigurationError("fps", f"must be positive, got {fps!r}")
        self.geometry = geometry if isinstance(geometry, RobotGeometry) else \
            robot_geometry(geometry)
        self.robot = self.geometry.robot
        self.fps = float(fps)
        self.title = title or self.robot.name
        self.sent = 0
        self.last_sent: np.ndarray | None = None
        self.url: str | None = None
        self._frames: list[tuple[float, np.ndarray]] = []
        self._runs: list[str] = []
        self._offset = 0.0  # simulated time of the current run's start in the recording
        self._last_wall = -np.inf
        self.realtime = bool(realtime)
        self._run_start: tuple[float, float] | None = None  # (wall, simulated) at a run's start
        self._server = None
        self._viz = None
        self._meshcat = _meshcat()[0]
        display_here = has_display()
        if mode == "auto":
            mode = "server" if display_here else "html"
            reason = "" if display_here else "no display (DISPLAY is not set)"
        else:
            reason = f"FFCT_LIVE={mode}" if os.environ.get("FFCT_LIVE") == mode else ""
        if mode == "server":
            import zmq

            try:
                self._start(open_browser if open_browser is not None else display_here)
            except (RuntimeError, OSError, zmq.ZMQError) as exc:  # no free port, no socket
                self.close()
                mode, reason = "html", f"the meshcat server did not start ({exc})"
        self.mode = mode
        if mode == "server":
            self.status = f"live view at {self.url} (meshcat, the page follows the run)"
        else:
            self.status = (f"live view: {reason or 'html mode'}; the frames are written as "
                           "an HTML animation at the end")

    @classmethod
    def for_robot(cls, robot: Robot | RobotGeometry, quiet: bool = False,
                  **kwargs: object) -> LiveViewer:
        """A viewer of ``robot`` (its geometry's warnings silenced when ``quiet``)."""
        import warnings

        with warnings.catch_warnings():
            if quiet:
                warnings.simplefilter("ignore")
            return cls(robot, **kwargs)  # type: ignore[arg-type]

    # ------------------------------------------------------------------ server
    def _start(self, open_browser: bool) -> None:
        from pinocchio.visualize import MeshcatVisualizer

        meshcat = self._meshcat
        with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints its URL
            vis = meshcat.Visualizer()
        self._server = vis
        self.url = vis.url()
        viz = MeshcatVisualizer(self.robot.model, self.geometry.visual, self.geometry.visual)
        viz.initViewer(viewer=vis)
        viz.loadViewerModel(rootNodeName=ROOT)
        self._viz = viz
        if open_browser:
            webbrowser.open(self.url, new=2)

    @property
    def server_process(self) -> object | None:
        """The meshcat server's ``subprocess.Popen`` (server mode), else ``None``."""
        if self._server is None:
            return None
        return self._server.window.server_proc

    # ------------------------------------------------------------------ frames
    def show(self, q: np.ndarray, t: float | None = None, force: bool = True) -> None:
        """Show configuration ``q`` (nq,) now; record it at simulated time ``t`` [s].

        Args:
            q: The robot's configuration.
            t: Simulated time; frames are recorded at :attr:`fps` per simulated second
                (for the HTML fallback), ``None`` records it as the next frame.
            force: Send it even if the last frame was sent less than ``1 / fps`` ago.
        """
        q = np.asarray(q, dtype=float)
        if t is None:
            t = (self._frames[-1][0] + 1.0 / self.fps) if self._frames else 0.0
        else:
            t = self._offset + float(t)
        if not self._frames or t >= self._frames[-1][0] + 1.0 / self.fps - 1e-9:
            self._frames.append((t, q.copy()))
        if self._viz is None:
            return
        now = time.perf_counter()
        if force or now - self._last_wall >= 1.0 / self.fps:
            self._send(q)
            self._last_wall = now

    def _send(self, q: np.ndarray) -> None:
        self._viz.display(q)  # type: ignore[union-attr]
        self.last_sent = q.copy()
        self.sent += 1

    def observer(self, label: str = "") -> Callable[[float, np.ndarray, np.ndarray], None]:
        """A simulator observer ``(t, q, v)`` that shows the run (one per run).

        Each run's frames follow the previous run's in the HTML fallback.
        """
        if self._frames:
            self._offset = self._frames[-1][0] + 1.0 / self.fps
        if label:
            self._runs.append(label)

        self._run_start = None

        def observe(t: float, q: np.ndarray, v: np.ndarray) -> None:
            if self._viz is not None and self.realtime:
                now = time.perf_counter()
                if self._run_start is None:
                    self._run_start = (now, t)
                ahead = (t - self._run_start[1]) - (now - self._run_start[0])
                if ahead > 0:  # the simulation is ahead of the wall clock
                    time.sleep(ahead)
            self.show(q, t, force=False)
        return observe

    def flush(self) -> None:
        """Send the last recorded frame if it is not the one on the page (server mode)."""
        if self._viz is not None and self._frames and (
                self.last_sent is None or not np.array_equal(self.last_sent, self._frames[-1][1])):
            self._send(self._frames[-1][1])

    @property
    def frames(self) -> int:
        """Number of frames recorded."""
        return len(self._frames)

    def html(self) -> str:
        """The recorded frames as a self-contained HTML page (a still for one frame)."""
        if not self._frames:
            raise FfctError("the live viewer has recorded no frame")
        times = np.array([t for t, _ in self._frames])
        qs = np.array([q for _, q in self._frames])
        if len(qs) == 1:
            return scene_html(self.geometry, qs[0], title=self.title)
        times = times[0] + np.arange(len(times)) / self.fps  # uniformly spaced frames
        runs = f" ({', then '.join(self._runs)})" if len(self._runs) > 1 else ""
        return scene_html(self.geometry, qs, times, title=self.title + runs)

    def finish(self, folder: str | Path, name: str = "live.html") -> Path | None:
        """End of the runs: in HTML mode write the frames to ``folder/name`` and say so.

        Returns:
            The file written (HTML mode), or ``None`` (server mode: the last frame is
            sent and the server stopped; the page keeps showing it).
        """
        if self.mode == "server":
            self.flush()
            self.close()
            return None
        if not self._frames:
            return None
        out = Path(folder) / name
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(self.html(), encoding="utf-8")
        return out

    def close(self) -> None:
        """Stop the meshcat server (server mode); the page keeps its last frame."""
        proc = self.server_process
        if proc is not None and proc.poll() is None:  # type: ignore[attr-defined]
            proc.kill()  # type: ignore[attr-defined]
            proc.wait()  # type: ignore[attr-defined]
        self._viz = None

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def __repr__(self) -> str:
        return f"LiveViewer({self.robot.name!r}, mode={self.mode!r}, url={self.url!r})"


def display(robot: Robot | RobotGeometry, q: np.ndarray | None = None,
            viewer: LiveViewer | None = None, **kwargs: object) -> LiveViewer:
    """Show ``robot`` at ``q`` (default: its ready configuration) in a live viewer.

    Args:
        robot: The robot (or its geometry).
        q: Its configuration (nq,).
        viewer: A viewer to reuse (default: a new one, see :class:`LiveViewer`).
        **kwargs: Passed to :class:`LiveViewer`.

    Returns:
        The viewer (show more configurations with ``viewer.show(q)``). Without a
        display it writes the still to a temporary HTML file and prints its path.
    """
    from ffct import catalog

    viewer = viewer or LiveViewer(robot, **kwargs)  # type: ignore[arg-type]
    rob = viewer.robot
    q = catalog.ready_configuration(rob) if q is None else rob.check_q(q)
    viewer.show(q)
    if viewer.mode == "html":
        folder = tempfile.mkdtemp(prefix="ffct-display-")
        out = Path(folder) / f"{rob.name}.html"
        out.write_text(scene_html(viewer.geometry, q, title=rob.name), encoding="utf-8")
        print(f"{viewer.status.split(';')[0]}: wrote {out} instead (open it in a browser)")
    else:
        print(viewer.status)
    return viewer
