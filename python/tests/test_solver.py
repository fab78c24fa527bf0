"""Solvers from Python: the same results as the command line, to the bit."""

import json
import subprocess
import threading

import numpy as np
import pytest

import crocus


def cli_solution(crocus_bin, path, out, *args):
    subprocess.run([crocus_bin, "solve", str(path), "--quiet", "--out", str(out), *args], check=False,
                   capture_output=True)
    with open(out / "solution.json") as f:
        return json.load(f)


@pytest.mark.parametrize("file", ["problems/solo12/trot.yaml", "problems/crocoddyl/anymal_walking.yaml"])
def test_problem_solve_equals_the_cli(root, crocus_bin, tmp_path, file):
    ref = cli_solution(crocus_bin, root / file, tmp_path)
    s = crocus.load_problem(root / file).solve()
    assert s.name == ref["solver"]
    assert s.cost == ref["cost"]
    assert s.stop == ref["stop"]
    assert s.iterations == ref["iterations"]
    assert s.converged == ref["converged"]
    for a, b in zip(s.xs, ref["xs"]):
        assert a.tolist() == b
    for a, b in zip(s.us, ref["us"]):
        assert a.tolist() == b
    for a, b in zip(s.K, ref["K"]):
        assert a.tolist() == b


@pytest.mark.parametrize("name,cls", [("ddp", crocus.DDP), ("box_fddp", crocus.BoxFDDP)])
def test_solver_classes_equal_the_cli(root, crocus_bin, tmp_path, name, cls):
    file = root / "problems/solo12/trot.yaml"
    ref = cli_solution(crocus_bin, file, tmp_path, "--solver", name)
    p = crocus.load_problem(file)
    s = cls(p)
    xs, us = p.initial_guess()
    s.solve(xs, us, max_iter=ref_max_iter(file))
    assert s.cost == ref["cost"]
    assert s.iterations == ref["iterations"]
    assert [x.tolist() for x in s.xs] == ref["xs"]


def ref_max_iter(file):
    for line in open(file):
        if line.strip().startswith("max_iter:"):
            return int(line.split(":")[1])
    return 100


def test_crocoddyl_interface_on_the_unicycle():
    p = crocus.load_problem("unicycle")
    s = crocus.DDP(p)
    with pytest.raises(RuntimeError, match="not solved yet"):
        s.cost
    assert s.solve() is True
    assert s.converged and s.iter < s.iterations
    assert len(s.xs) == p.T + 1 and len(s.us) == p.T
    assert s.K[0].shape == (2, 3) and s.k[0].shape == (2,)
    assert s.Vxx[0].shape == (3, 3)
    assert s.history[-1]["cost"] == s.cost
    assert np.allclose(s.xs[-1], 0, atol=5e-2)
    # Warm start from the solution: converges at once.
    s2 = crocus.DDP(p)
    assert s2.solve(s.xs, s.us, is_feasible=True)
    assert s2.iterations <= 2
    assert s2.cost == pytest.approx(s.cost, rel=1e-12)


def test_callbacks_see_every_iteration_and_their_errors_are_raised():
    p = crocus.load_problem("unicycle")
    s = crocus.FDDP(p)
    seen = []
    s.add_callback(lambda r: seen.append((r["iter"], r["cost"])))
    s.solve()
    assert [c for _, c in seen] == [h["cost"] for h in s.history]

    s = crocus.FDDP(p)

    def boom(record):
        raise KeyError("from the callback")

    s.add_callback(boom)
    with pytest.raises(KeyError, match="from the callback"):
        s.solve()


def test_settings_are_checked():
    s = crocus.FDDP(crocus.load_problem("unicycle"))
    s.th_stop = 1e-12
    assert s.th_stop == 1e-12
    with pytest.raises(ValueError, match="th_stop"):
        s.th_stop = -1.0
    s.max_iter = 3
    assert s.max_iter == 3
    with pytest.raises(ValueError, match="init_xs: expected 21 arrays"):
        s.solve(init_xs=[np.zeros(3)])


def test_typed_solver_error(root):
    """A non-finite initial guess: the solver's typed error, as its exception class."""
    p = crocus.load_problem("unicycle")
    s = crocus.DDP(p)
    xs, us = p.initial_guess()
    us[5] = np.array([1e300, 1e300])
    with pytest.raises(crocus.SolverError) as e:
        s.solve(xs, us)
    assert isinstance(e.value, crocus.NonFiniteInitialCost)
    assert e.value.knot is not None


def test_solves_in_two_threads_give_the_serial_solve(root):
    """Two serial solves running at once in two Python threads (the GIL
    released, test_python_runs_while_a_solve_runs) give the cost of one
    solve alone, to the bit. Their speed-up is not asserted: a timing
    depends on the machine's load (CI's run failed on it while the cores
    were busy)."""
    problems = []
    for _ in range(3):
        p = crocus.load_problem(root / "problems/solo12/trot.yaml")
        p.parallel = False
        problems.append(p)
    solvers = [crocus.FDDP(p) for p in problems]
    guess = problems[0].initial_guess()
    solvers[2].solve(*guess)
    threads = [threading.Thread(target=s.solve, args=guess) for s in solvers[:2]]
    for th in threads:
        th.start()
    for th in threads:
        th.join()
    assert solvers[0].cost == solvers[1].cost == solvers[2].cost
    assert solvers[0].iterations == solvers[2].iterations


def test_python_runs_while_a_solve_runs(root):
    """The GIL is free during a solve: the main thread counts while another
    thread solves (with the GIL held it could not count at all)."""
    p = crocus.load_problem(root / "problems/solo12/trot.yaml")
    p.parallel = False
    s = crocus.FDDP(p)
    guess = p.initial_guess()
    done = threading.Event()
    started = threading.Event()

    def run():
        started.set()
        s.solve(*guess)
        done.set()

    th = threading.Thread(target=run)
    th.start()
    started.wait()
    count = 0
    while not done.is_set():
        count += 1
    th.join()
    assert s.converged
    assert count > 1000, count


def test_risk_sensitive_equals_the_cli(root, crocus_bin, tmp_path):
    """The paper's protocol from Python: FDDP warm start, the contact-uncertainty
    noise at its solution, the exact recursion; the CLI's solution to the bit."""
    file = root / "problems/solo12/swing_risk.yaml"
    ref = cli_solution(crocus_bin, file, tmp_path)
    p = crocus.load_problem(file)
    s = crocus.RiskSensitive(p)
    assert isinstance(s, crocus.Solver)
    s.solve()
    assert s.name == ref["solver"]
    assert s.cost == ref["cost"] and s.iterations == ref["iterations"]
    assert [K.tolist() for K in s.K] == ref["K"]
    assert s.risk["sigma"] == 1e-3 and s.risk["recursion"] == "exact"
    assert np.isfinite(s.risk["objective"])
    assert crocus.FDDP(p).risk is None


def test_risk_breakdown_is_typed(root):
    p = crocus.load_problem(root / "problems/solo12/swing_risk.yaml")
    s = crocus.RiskSensitive(p, sigma=1e3)
    with pytest.raises(crocus.RiskBreakdown) as e:
        s.solve()
    assert e.value.knot == 60 and e.value.sigma == 1e3 and e.value.iter == 0
    assert "not positive definite" in e.value.condition


def test_risk_sensitive_settings_are_checked(root):
    with pytest.raises(ValueError, match="no `solver.noise` section"):
        crocus.RiskSensitive(crocus.load_problem("unicycle"), sigma=1.0)
    p = crocus.load_problem(root / "problems/solo12/swing_risk.yaml")
    with pytest.raises(ValueError, match="recursion `fast`"):
        crocus.RiskSensitive(p, recursion="fast")
    with pytest.raises(ValueError, match="σ must be a finite number"):
        crocus.RiskSensitive(p, sigma=float("inf"))
