"""Bad input as a new user types it: each one a named error, one line, exit code 2.

Every case names the error class it must raise (``usage`` for an argument that
argparse's type check refuses) and the line it prints; none may print a traceback,
exit 0 with a wrong result, or write anything. The cases of issue 24 come first,
then the same families: robot files, masses and inertias, starts outside the joint
limits, unknown frames, state vectors given to a controller, durations, rates, gains,
frame rates, seeds, counts, output folders and log files.
"""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

import ffct
import ffct.cli
from ffct.cli import main

SIMULATE = ["simulate", "--controller", "simplified", "--no-plots", "--quiet", "--duration",
            "0.2"]
SWEEP = ["sweep", "planar-two-arm", "--points", "3", "--quiet"]

INERTIAL = ('<inertial><origin xyz="{com}" rpy="0 0 0"/><mass value="{mass}"/>'
            '<inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial>')
LIMIT = '<limit lower="-3" upper="3" effort="50" velocity="2"/>'


def inertial(mass="1.0", ixx="0.01", iyy="0.02", izz="0.02", com="0.1 0 0"):
    return INERTIAL.format(mass=mass, ixx=ixx, iyy=iyy, izz=izz, com=com)


def two_link(l1=None, l2=None, j1=LIMIT, axis="0 0 1", xyz="0.2 0 0"):
    """A body and two revolute joints, j1 (body -> l1) and j2 (l1 -> l2), and a fixed tip."""
    body = inertial("10.0", "1", "1", "1", "0 0 0")
    return ('<robot name="test">'
            f'<link name="body">{body}</link>'
            f'<joint name="j1" type="revolute"><parent link="body"/><child link="l1"/>'
            f'<origin xyz="{xyz}" rpy="0 0 0"/><axis xyz="{axis}"/>{j1}</joint>'
            f'<link name="l1">{l1 or inertial()}</link>'
            f'<joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>'
            f'<origin xyz="0.2 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>{LIMIT}</joint>'
            f'<link name="l2">{l2 or inertial()}</link>'
            '<joint name="tip_joint" type="fixed"><parent link="l2"/><child link="tip"/>'
            '</joint><link name="tip"/></robot>')


ROBOT_FILES = {
    "empty.urdf": "",
    "binary.urdf": bytes(range(256)) * 4,
    "truncated.urdf": two_link()[:120],
    "html.urdf": "<html><body>not a robot</body></html>",
    "no_links.urdf": '<robot name="r"></robot>',
    "nan_mass.urdf": two_link(l1=inertial(mass="nan")),
    "inf_mass.urdf": two_link(l1=inertial(mass="inf")),
    "negative_mass.urdf": two_link(l1=inertial(mass="-1")),
    "massless_leaf.urdf": two_link(l2=inertial("0", "0", "0", "0")),
    "huge_mass.urdf": two_link(l1=inertial(mass="1e300")),
    "nan_inertia.urdf": two_link(l1=inertial(ixx="nan")),
    "negative_inertia.urdf": two_link(l1=inertial(ixx="-1")),
    "zero_axis.urdf": two_link(axis="0 0 0"),
    "nan_origin.urdf": two_link(xyz="nan 0 0"),
    "good.urdf": two_link(),
    "continuous.urdf": two_link(j1="").replace('name="j1" type="revolute"',
                                               'name="j1" type="continuous"'),
}


@pytest.fixture
def files(tmp_path, monkeypatch):
    """The robot files above, and a short log, in the current folder."""
    monkeypatch.chdir(tmp_path)
    for name, text in ROBOT_FILES.items():
        (tmp_path / name).write_bytes(text if isinstance(text, bytes) else text.encode())
    (tmp_path / "folder.urdf").mkdir()
    (tmp_path / "folder.gif").mkdir()
    (tmp_path / "loop1").symlink_to("loop2")
    (tmp_path / "loop2").symlink_to("loop1")
    (tmp_path / "a_file").write_text("")
    return tmp_path


@pytest.fixture
def raised(monkeypatch):
    """The class of the ffct error that ``main`` reported (``usage``: argparse refused)."""
    seen: list[str] = []
    real = ffct.cli._one_line

    def record(exc):
        seen.append(type(exc).__name__)
        return real(exc)

    monkeypatch.setattr(ffct.cli, "_one_line", record)
    return seen


# (id, argv, error class or "usage", the message after "ffct CMD: error: ")
CLI_CASES = [
    # issue 24's cases
    ("angle 1e300", [*SIMULATE, "--angles", "left_shoulder=1e300"], "ConfigurationError",
     "--angles: joint 'left_shoulder' at 1e+300 deg is outside its limits [-180, 180] deg (from "
     "the robot's URDF); choose a value within them"),
    ("angle 720", [*SIMULATE, "--angles", "left_shoulder=720"], "ConfigurationError",
     "--angles: joint 'left_shoulder' at 720 deg is outside its limits [-180, 180] deg"),
    ("out empty", [*SIMULATE, "--out", ""], "usage",
     "argument --out: '' is an empty name; name a folder (it is created if needed), e.g. --out "
     "results, or --out . for the current folder"),
    ("fps 0", ["animate", "log.npz", "--fps", "0", "--out", "a.gif"], "usage",
     "argument --fps: must be finite and > 0, got 0"),
    ("out too long", [*SIMULATE, "--out", "x" * 300], "usage",
     f"argument --out: 'xxxxxxxxxxxx...xxxxxxxx' in '{'x' * 40}...' is 300 bytes long; the file "
     "system allows names of at most 255 bytes"),
    ("points 1e12", ["sweep", "planar-two-arm", "--points", "1000000000000"], "UsageError",
     "--points 1000000000000: the sweep's results would need 480 TiB (528 bytes per point, T is "
     "4 x 4), more than the"),
    ("truncated npz", ["animate", "truncated.npz", "--out", "a.gif"], "LogFileError",
     "'truncated.npz' is not a simulation log written by ffct simulate: a truncated or damaged "
     ".npz archive"),
    ("text log", ["animate", "good.urdf", "--out", "a.gif"], "LogFileError",
     "'good.urdf' is not a simulation log written by ffct simulate: not an .npz archive"),
    ("csv log", ["animate", "log.csv", "--out", "a.gif"], "LogFileError",
     "'log.csv' is not a simulation log written by ffct simulate: not an .npz archive (a log is "
     "the zip of arrays that ffct simulate writes as log_*.npz; CSV logs cannot be read back)"),
    # malformed, binary, empty robot files
    ("empty urdf", ["info", "empty.urdf"], "RobotFileError",
     "cannot load robot description 'empty.urdf': not well-formed XML (no element found"),
    ("binary urdf", ["info", "binary.urdf"], "RobotFileError",
     "cannot load robot description 'binary.urdf': not well-formed XML"),
    ("truncated urdf", [*SIMULATE, "--robot", "truncated.urdf"], "RobotFileError",
     "cannot load robot description 'truncated.urdf': not well-formed XML (unclosed token"),
    ("html urdf", ["info", "html.urdf"], "RobotFileError",
     "cannot load robot description 'html.urdf': root element is <html>, expected <robot>"),
    ("no links", ["sweep", "no_links.urdf"], "RobotFileError",
     "cannot load robot description 'no_links.urdf': the URDF has no <link>"),
    ("folder urdf", ["info", "folder.urdf"], "RobotFileError",
     "cannot load robot description 'folder.urdf': not a file"),
    ("missing urdf", ["info", "missing.urdf"], "RobotFileError",
     "cannot load robot description 'missing.urdf': file not found"),
    ("unknown robot", ["info", "warp-drive"], "UnknownRobotError",
     "robot 'warp-drive' is not a catalog robot"),
    ("zero axis", ["info", "zero_axis.urdf"], "UrdfError",
     "cannot load robot description 'zero_axis.urdf': joint 'j1' <axis>: the axis is the zero "
     "vector"),
    ("nan origin", ["info", "nan_origin.urdf"], "UrdfError",
     "joint 'j1' <origin>: xyz='nan 0 0' is not 3 finite numbers"),
    # masses and inertias
    ("nan mass", [*SIMULATE, "--robot", "nan_mass.urdf"], "LinkInertialError",
     "'nan_mass.urdf': link 'l1' (moved by joint 'j1'): <mass value='nan'> is not finite"),
    ("inf mass", ["info", "inf_mass.urdf"], "LinkInertialError",
     "link 'l1' (moved by joint 'j1'): <mass value='inf'> is not finite"),
    ("negative mass", ["info", "negative_mass.urdf"], "LinkInertialError",
     "link 'l1' (moved by joint 'j1'): negative mass -1 kg"),
    ("massless leaf", ["info", "massless_leaf.urdf"], "MasslessJointError",
     "robot 'test': joint(s) 'j2' move no mass"),
    ("huge mass", ["info", "huge_mass.urdf"], "InvalidMassError+", "robot 'test': "),
    ("nan inertia", ["info", "nan_inertia.urdf"], "LinkInertialError",
     "link 'l1' (moved by joint 'j1'): <inertia ixx='nan'> is not finite"),
    ("negative inertia", ["info", "negative_inertia.urdf"], "LinkInertialError",
     "inertia must be positive semi-definite; its principal moments are -1, 0.02, 0.02 kg m^2"),
    ("mass error 1e300", [*SIMULATE, "--mass-error", "1e300"], "ConfigurationError",
     "Imperfections.mass_error: must be > -1 and <= 1000 (a relative error), got 1e+300"),
    ("mass error -1", [*SIMULATE, "--mass-error", "-1"], "ConfigurationError",
     "Imperfections.mass_error: must be > -1 and <= 1000 (a relative error), got -1.0"),
    ("payload -2 kg", [*SWEEP, "--payload", "right_tip=-2"], "UsageError",
     "--payload expects FRAME=KG with a mass > 0, got 'right_tip=-2'"),
    ("payload nan kg", [*SWEEP, "--payload", "right_tip=nan"], "UsageError",
     "--payload expects FRAME=KG with a mass > 0, got 'right_tip=nan'"),
    # starts outside the joint limits
    ("angle -181", [*SIMULATE, "--angles", "right_elbow=-181"], "ConfigurationError",
     "--angles: joint 'right_elbow' at -181 deg is outside its limits [-180, 180] deg"),
    ("q outside limits", [*SWEEP, "--q", "0,0,1,0,0,0,0,7"], "ConfigurationError",
     "--q: joint 'right_elbow' at 401.07 deg is outside its limits [-180, 180] deg"),
    ("q body far away", [*SWEEP, "--q", "1e300,0,1,0,0,0,0,0"], "ConfigurationError",
     "--q: the body position [1e+300, 0.0] m is more than 1e+06 m from the origin"),
    ("urdf start outside", [*SIMULATE, "--robot", "good.urdf", "--angles", "j1=200"],
     "ConfigurationError", "--angles: joint 'j1' at 200 deg is outside its limits [-171.887, "
     "171.887] deg"),
    ("continuous 4000 deg", ["sweep", "continuous.urdf", "--points", "3", "--angles",
                             "j1=4000"], "ConfigurationError",
     "--angles: joint 'j1' (continuous) at 4000 deg: more than 3600 deg (ten turns); give the "
     "angle in degrees, within a turn"),
    ("unknown joint", [*SIMULATE, "--angles", "elbow=10"], "JointNotFoundError",
     "joint 'elbow' not found in robot 'planar-two-arm'"),
    ("body joint angle", [*SIMULATE, "--angles", "root_joint=10"], "ConfigurationError",
     "root_joint: is the body joint; set the body pose with body=..."),
    ("q quaternion", ["sweep", "spacecraft-7dof", "--points", "3", "--q", "0,0,0,0,0,0,2,"
                      + ",".join(["0"] * 7)], "ConfigurationError",
     "--q: the body orientation quaternion q[3:7] must have unit norm"),
    ("q wrong length", [*SWEEP, "--q", "0,0,1"], "ConfigurationError",
     "--q: expected shape (8,), got (3,)"),
    # unknown frames
    ("endpoint frame", [*SWEEP, "--endpoint", "hand"], "FrameNotFoundError",
     "frame 'hand' not found in robot 'planar_two_arm'"),
    ("payload frame", [*SWEEP, "--payload", "hand=1"], "FrameNotFoundError",
     "frame 'hand' not found in robot 'planar_two_arm'"),
    ("info endpoint", ["info", "spacecraft-7dof", "--endpoint", "hand"], "FrameNotFoundError",
     "frame 'hand' not found in robot 'spacecraft_7dof'"),
    # durations, rates
    ("duration 1e300", [*SIMULATE[:-1], "1e300"], "ConfigurationError",
     "SimulationSettings.duration: a 1e+300 s run at 60 Hz logs 6e+301 samples of 496 bytes"),
    ("duration 1e-9", [*SIMULATE[:-1], "1e-9"], "ConfigurationError",
     "SimulationSettings.duration: 1e-09 s is shorter than one control period (0.01667 s at "
     "60 Hz)"),
    ("duration nan", [*SIMULATE[:-1], "nan"], "usage",
     "argument --duration: must be finite and > 0, got nan"),
    ("physics rate 1e300", [*SIMULATE, "--physics-rate", "1e300"], "ConfigurationError",
     "SimulationSettings.physics_rate: 1e+300 Hz is 1.67e+298 physics steps per control period "
     "at 60 Hz; at most 1e+06"),
    ("control above physics", [*SIMULATE, "--control-rate", "2000"], "ConfigurationError",
     "SimulationSettings: the control rate cannot exceed the physics rate (2000 Hz > 1000 Hz)"),
    ("control rate tiny", [*SIMULATE, "--control-rate", "1e-300"], "ConfigurationError",
     "SimulationSettings.duration: 0.2 s is shorter than one control period (1e+300 s at 1e-300 "
     "Hz)"),
    ("control rate -60", [*SIMULATE, "--control-rate", "-60"], "usage",
     "argument --control-rate: must be finite and > 0, got -60"),
    # frame rates, speeds, sizes
    ("fps nan", ["animate", "log.npz", "--fps", "nan", "--out", "a.gif"], "usage",
     "argument --fps: must be finite and > 0, got nan"),
    ("fps inf", ["animate", "log.npz", "--fps", "inf", "--out", "a.html"], "usage",
     "argument --fps: must be finite and > 0, got inf"),
    ("fps -12", ["animate", "log.npz", "--fps", "-12", "--out", "a.gif"], "usage",
     "argument --fps: must be finite and > 0, got -12"),
    ("speed 0", ["animate", "log.npz", "--speed", "0", "--out", "a.gif"], "usage",
     "argument --speed: must be finite and > 0, got 0"),
    ("size 0", ["animate", "log.npz", "--size", "0", "--out", "a.gif"], "usage",
     "argument --size: must be an integer >= 1, got 0"),
    ("size 10", ["animate", "log.npz", "--size", "10", "--out", "a.gif"], "ConfigurationError",
     "size_px: must be an integer in 64..4096, got 10"),
    ("format", ["animate", "log.npz", "--out", "a.avi"], "ConfigurationError",
     "--out: unknown format '.avi'; formats are: .html, .gif, .mp4"),
    # seeds, counts
    ("seed 1e3", [*SIMULATE, "--seed", "1e3"], "usage",
     "argument --seed: expected an integer, got '1e3'"),
    ("seed -1", [*SIMULATE, "--seed", "-1"], "usage",
     "argument --seed: must be an integer >= 0, got -1"),
    ("log every 0", [*SIMULATE, "--log-every", "0"], "usage",
     "argument --log-every: must be an integer >= 1, got 0"),
    ("log every 2.5", [*SIMULATE, "--log-every", "2.5"], "usage",
     "argument --log-every: expected an integer, got '2.5'"),
    ("points 1.5", [*SWEEP[:2], "--points", "1.5"], "usage",
     "argument --points: expected an integer, got '1.5'"),
    ("points -5", [*SWEEP[:2], "--points", "-5"], "usage",
     "argument --points: must be an integer >= 1, got -5"),
    ("jobs huge", [*SWEEP, "--jobs", "1000000000"], "usage",
     f"argument --jobs: must be at most {4 * (os.cpu_count() or 1)} (4 per core; this machine "
     f"has {os.cpu_count()} cores, and each worker needs about 100 MB), got 1000000000"),
    ("max arms 0", ["bench", "--quick", "--max-arms", "0"], "usage",
     "argument --max-arms: must be an integer >= 1, got 0"),
    ("imperfections empty", [*SIMULATE, "--imperfections", ""], "ConfigurationError",
     "imperfections: '' has an empty preset name; presets are: none"),
    ("imperfections comma", [*SIMULATE, "--imperfections", "paper,"], "ConfigurationError",
     "imperfections: 'paper,' has an empty preset name"),
    ("low above high", [*SWEEP, "--low", "10", "--high", "1"], "UsageError",
     "--low must be below --high, got 10 and 1"),
    # output folders
    ("out a file", [*SIMULATE, "--out", "a_file"], "usage",
     "argument --out: 'a_file' is an existing file, not a folder"),
    ("out below a file", [*SIMULATE, "--out", "a_file/run"], "usage",
     "argument --out: 'a_file/run' cannot be created:"),
    ("out path too long", [*SIMULATE, "--out", "/".join(["y" * 200] * 25)], "usage",
     f"argument --out: '{'y' * 40}...' is too long: the files written there would have paths "
     "over 4096 bytes"),
    ("out dangling link", [*SIMULATE, "--out", "loop1"], "usage",
     "argument --out: 'loop1' is a symbolic link to 'loop2', which does not exist"),
    ("animation a folder", ["animate", "log.npz", "--out", "folder.gif"], "OutputFolderError",
     "output folder '.': 'folder.gif' in it is a folder; name a file"),
]


@pytest.fixture
def logs(files):
    """log.npz, log.csv and truncated.npz of a short run, in the current folder."""
    res = ffct.run_scenario("endpoint", "planar-two-arm", "simplified", 0.2)
    res.log.save_npz(files / "log.npz")
    res.log.save_csv(files / "log.csv")
    data = (files / "log.npz").read_bytes()
    (files / "truncated.npz").write_bytes(data[: len(data) * 2 // 3])
    return files


@pytest.mark.parametrize("argv, error, message", [c[1:] for c in CLI_CASES],
                         ids=[c[0] for c in CLI_CASES])
def test_a_bad_input_is_one_named_line_and_exit_code_2(logs, capsys, raised, argv, error,
                                                       message):
    before = sorted(os.listdir(logs))
    assert main(argv) == 2
    captured = capsys.readouterr()
    err = captured.err
    assert err.endswith("\n") and len(err.splitlines()) == 1, err
    assert "Traceback" not in err + captured.out
    assert err.startswith(f"ffct {argv[0]}: error: ") and message in err, err
    if error == "usage":
        assert raised == [] and err.rstrip().endswith(f"(see 'ffct {argv[0]} --help')")
    elif error.endswith("+"):  # the class or a subclass
        assert issubclass(getattr(ffct, raised[0]), getattr(ffct, error[:-1])), raised
    else:
        assert raised == [error]
    assert sorted(os.listdir(logs)) == before  # nothing written, no output folder made


def test_too_long_an_out_name_is_refused_before_anything_is_looked_up(tmp_path):
    """ENAMETOOLONG from a lookup would be exit 1; the type check sees it first."""
    from ffct.commands._args import output_dir

    for text in ("x" * 256, str(tmp_path / ("é" * 128)), "a\0b"):
        with pytest.raises(Exception) as caught:
            output_dir(text)
        assert type(caught.value).__name__ == "ArgumentTypeError", caught.value
    assert output_dir(str(tmp_path / "résultats ✓")).name == "résultats ✓"


def test_a_continuous_joint_takes_up_to_ten_turns(files, capsys):
    """Within the bound a continuous joint's angle is used modulo a turn."""
    from ffct.commands._args import configuration_from_args

    robot = ffct.load_robot("continuous.urdf")
    q = configuration_from_args(robot, None, "j1=3590")
    i = robot.model.idx_qs[robot.model.getJointId("j1")]
    np.testing.assert_allclose(q[i:i + 2], [math.cos(math.radians(-10)),
                                            math.sin(math.radians(-10))], atol=1e-12)


def test_a_unicode_out_folder_is_fine(tmp_path, capsys):
    out = tmp_path / "résultats ✓ 結果"
    assert main([*SIMULATE, "--out", str(out)]) == 0
    assert (out / "metrics.json").is_file()


# ---------------------------------------------------------------- the library
@pytest.fixture(scope="module")
def planar():
    return ffct.load("planar-two-arm")


@pytest.fixture(scope="module")
def controller(planar):
    return ffct.SimplifiedController(planar, ffct.endpoint_tasks(planar))


def q_with(planar, index, value):
    q = ffct.ready_configuration(planar).astype(object)
    q[index] = value
    return q


API_CASES = [
    ("load_robot(None)", lambda p, c: ffct.load_robot(None), ffct.RobotFileError,
     r"cannot load robot description 'None': expected the path of a URDF file \(a str or "
     r"os.PathLike\), got NoneType"),
    ("load_robot(42)", lambda p, c: ffct.load_robot(42), ffct.RobotFileError,
     r"'42': expected the path of a URDF file \(a str or os.PathLike\), got int"),
    ("load_robot(bytes)", lambda p, c: ffct.load_robot(b"robot.urdf"), ffct.RobotFileError,
     r"got bytes"),
    ("load_robot(base)", lambda p, c: ffct.load_robot("x.urdf", base="wheeled"),
     ffct.BaseKindError, r"unknown base kind 'wheeled'"),
    ("seed -1", lambda p, c: ffct.Imperfections(seed=-1), ffct.ConfigurationError,
     r"Imperfections.seed: must be an integer >= 0 \(numpy's random generators take no "
     r"negative seed\), got -1"),
    ("seed 1.5", lambda p, c: ffct.Imperfections(seed=1.5), ffct.ConfigurationError,
     r"Imperfections.seed: must be an integer >= 0"),
    ("seed True", lambda p, c: ffct.Imperfections(seed=True), ffct.ConfigurationError,
     r"Imperfections.seed: must be an integer >= 0 .*, got True"),
    ("q short", lambda p, c: c.compute(np.zeros(3), np.zeros(p.nv), np.zeros(c.task_dim)),
     ffct.ConfigurationError, r"q: expected shape \(8,\), got \(3,\)"),
    ("q nan", lambda p, c: c.compute(q_with(p, 4, math.nan).astype(float), np.zeros(p.nv),
                                     np.zeros(c.task_dim)),
     ffct.ConfigurationError, r"q: entries \[4\] are NaN or infinite"),
    ("q text", lambda p, c: c.compute(q_with(p, 4, "a"), np.zeros(p.nv), np.zeros(c.task_dim)),
     ffct.ConfigurationError, r"q: not a numeric vector"),
    ("q None", lambda p, c: c.compute(None, np.zeros(p.nv), np.zeros(c.task_dim)),
     ffct.ConfigurationError, r"q: expected shape \(8,\), got \(\)"),
    ("v long", lambda p, c: c.compute(ffct.ready_configuration(p), np.zeros(p.nv + 1),
                                      np.zeros(c.task_dim)),
     ffct.ConfigurationError, r"v: expected shape \(7,\), got \(8,\)"),
    ("v inf", lambda p, c: c.compute(ffct.ready_configuration(p), np.full(p.nv, np.inf),
                                     np.zeros(c.task_dim)),
     ffct.ConfigurationError, r"v: entries \[0, 1, 2, 3, 4, 5, 6\] are NaN or infinite"),
    ("a short", lambda p, c: c.compute(ffct.ready_configuration(p), np.zeros(p.nv), np.zeros(1)),
     ffct.ConfigurationError, r"desired_accel: expected shape \(4,\) \(tasks left_tip\[xy\], "
                              r"right_tip\[xy\]\), got \(1,\)"),
    ("a nan", lambda p, c: c.compute(ffct.ready_configuration(p), np.zeros(p.nv),
                                     np.full(c.task_dim, np.nan)),
     ffct.ConfigurationError, r"entries \[0, 1, 2, 3\] are NaN or infinite"),
    ("unknown task frame", lambda p, c: ffct.SimplifiedController(p, [ffct.EndpointTask("hand",
                                                                                         "xy")]),
     ffct.FrameNotFoundError, r"frame 'hand' not found in robot 'planar_two_arm'"),
    ("settings nan", lambda p, c: ffct.SimulationSettings(duration=math.nan),
     ffct.ConfigurationError, r"SimulationSettings.duration: must be finite and positive \[s\], "
                              r"got nan"),
    ("settings log_every", lambda p, c: ffct.SimulationSettings(log_every=1.5),
     ffct.ConfigurationError, r"SimulationSettings.log_every: must be an integer >= 1, got 1.5"),
    ("gains kp -1", lambda p, c: ffct.TaskSpacePD(kp=-1.0, kv=2.0), ffct.ConfigurationError,
     r"kp"),
    ("gains kv nan", lambda p, c: ffct.TaskSpacePD(kp=4.0, kv=math.nan), ffct.ConfigurationError,
     r"kv"),
    ("mass error", lambda p, c: ffct.Imperfections(mass_error=1e300), ffct.ConfigurationError,
     r"Imperfections.mass_error: must be > -1 and <= 1000"),
    ("presets []", lambda p, c: __import__("ffct.simulation.imperfections", fromlist=["x"])
     .combine([]), ffct.ConfigurationError, r"imperfections: \[\] has an empty preset name"),
    ("animation fps inf", lambda p, c: __import__("ffct.viz.runs", fromlist=["x"]).frame_indices(
        np.linspace(0, 1, 5), math.inf), ffct.ConfigurationError,
     r"fps: must be finite and positive, got inf"),
]


@pytest.mark.parametrize("call, error, message", [c[1:] for c in API_CASES],
                         ids=[c[0] for c in API_CASES])
def test_a_bad_argument_to_the_library_is_a_named_one_line_error(planar, controller, call,
                                                                 error, message):
    with pytest.raises(error, match=message) as caught:
        call(planar, controller)
    assert len(str(caught.value).splitlines()) == 1
