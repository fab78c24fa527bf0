"""The simulator from Python: the command line's log, to the bit."""

import json
import subprocess

import numpy as np
import pytest

import crocus


def test_simulate_equals_the_cli(root, crocus_bin, tmp_path):
    file = root / "problems/solo12/trot.yaml"
    subprocess.run([crocus_bin, "solve", str(file), "--quiet", "--out", str(tmp_path)], check=True, capture_output=True)
    block = "0.1,0.05,0.1,0.1,0.02"
    subprocess.run([crocus_bin, "simulate", str(tmp_path / "solution.json"), "--block", block, "--quiet"],
                   check=False, capture_output=True)
    with open(tmp_path / "simulation.json") as f:
        ref = json.load(f)

    s = crocus.load_problem(file).solve()
    log = crocus.simulate(s, blocks=[[0.1, 0.05, 0.1, 0.1, 0.02]])
    n = len(log["t"])
    assert log["q"].shape[0] == n and log["forces"].shape[1:] == (4, 3)
    assert log["contacts"] == ref["contacts"]
    # The file keeps every `every`-th step of the simulator (one per control period).
    every = round(ref["dt"] / (log["t"][1] - log["t"][0]))
    assert every == 10
    t = log["t"][every - 1 :: every]
    assert t.tolist() == ref["t"]
    assert log["q"][every - 1 :: every].tolist() == ref["q"]
    assert log["diverged_at"] is None or log["diverged_at"] > 0


def test_simulate_without_blocks_plays_to_the_end(root):
    p = crocus.load_problem(root / "problems/solo12/single_step.yaml")
    s = p.solve()
    log = crocus.simulate(s)
    assert log["diverged_at"] is None
    assert log["knots_played"] == p.T
    assert np.all(np.isfinite(log["q"]))
    assert log["forces"][:, :, 2].max() > 0  # the feet push on the floor


def test_simulate_errors(root):
    s = crocus.DDP(crocus.load_problem("unicycle"))
    s.solve()
    with pytest.raises(ValueError, match="has no robot"):
        crocus.simulate(s)
    t = crocus.FDDP(crocus.load_problem(root / "problems/solo12/trot.yaml"))
    with pytest.raises(RuntimeError, match="not solved yet"):
        crocus.simulate(t)
    t.solve()
    with pytest.raises(ValueError, match=r"blocks\[0\]: expected 5 numbers"):
        crocus.simulate(t, blocks=[[0.1, 0.2]])
    with pytest.raises(ValueError, match=r"blocks\[0\] = .*sizes and height positive"):
        crocus.simulate(t, blocks=[[0.1, 0.2, -0.1, 0.1, 0.02]])
    with pytest.raises(ValueError, match="torque_limit"):
        crocus.simulate(t, torque_limit=-1.0)
