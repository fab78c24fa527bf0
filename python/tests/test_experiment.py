"""The paper's experiments from Python: the command line's summary."""

import json
import subprocess

import pytest

import crocus


def test_run_experiment_equals_the_cli(root, crocus_bin, tmp_path):
    file = root / "problems/experiments/trot_monte_carlo.yaml"
    cli_out = tmp_path / "cli"
    subprocess.run([crocus_bin, "experiment", str(file), "--samples", "3", "--seed", "7", "--quiet",
                    "--out", str(cli_out)], check=True, capture_output=True)
    with open(cli_out / "summary.json") as f:
        ref = json.load(f)
    r = crocus.run_experiment(file, out=tmp_path / "py", samples=3, seed=7)
    assert r["summary"] == ref
    # The printed table (what `crocus experiment` prints) holds table.md's.
    assert (cli_out / "table.md").read_text().strip() in r["table"]
    assert any(f.endswith("summary.json") for f in r["files"])


def test_run_experiment_errors(root, tmp_path):
    with pytest.raises(FileNotFoundError, match="no such experiment file"):
        crocus.run_experiment(tmp_path / "none.yaml")
    bad = tmp_path / "bad.yaml"
    bad.write_text("experiment: dance\n")
    with pytest.raises(crocus.ProblemFileError) as e:
        crocus.run_experiment(bad, out=tmp_path / "o")
    assert e.value.line == 1
    with pytest.raises(ValueError, match="samples = 0"):
        crocus.run_experiment(root / "problems/experiments/trot_monte_carlo.yaml", samples=0)
