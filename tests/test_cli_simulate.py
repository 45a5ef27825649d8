"""``ffct simulate`` on robots other than the paper's two."""

import json

from ffct.cli import main


def test_simulate_runs_the_endpoint_scenario_on_any_catalog_robot(tmp_path):
    out = tmp_path / "panda"
    assert main(["simulate", "--robot", "panda-spacecraft", "--duration", "0.2",
                 "--controller", "simplified", "--no-plots", "--quiet", "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())
    assert set(metrics["simplified"]["metrics"]["position"]) == {"arm endpoint (circle)"}
    assert metrics["arguments"]["robot"] == "panda-spacecraft"


def test_simulate_honours_lock_on_a_catalog_robot(tmp_path):
    out = tmp_path / "locked"
    assert main(["simulate", "--robot", "spacecraft-dual-7dof", "--lock", "left_joint1",
                 "--duration", "0.1", "--controller", "simplified", "--no-plots", "--quiet",
                 "--out", str(out)]) == 0
    import numpy as np

    log = np.load(out / "log_simplified.npz")
    assert log["q"].shape[1] == 7 + 13  # the locked joint left the state
