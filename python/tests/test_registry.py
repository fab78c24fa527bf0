"""Python action models named in problem files (crocus.register_model)."""

import numpy as np
import pytest

import crocus
from test_action_model import Unicycle

YAML = """\
name: registered
x0: [-1, -1, 1]
phases:
  - knots: 20
    model: {{type: {name}{params}}}
solver: {{kind: ddp, max_iter: 100, init: cold}}
"""


def problem_file(tmp_path, name, params=""):
    path = tmp_path / f"{name}.yaml"
    path.write_text(YAML.format(name=name, params=params))
    return path


def test_a_registered_model_builds_from_the_file_with_its_parameters(tmp_path):
    made = []

    @crocus.register_model("test_unicycle")
    class Registered(Unicycle):
        """A unicycle registered by a test."""

        def __init__(self, dt=0.1, wx=10.0, wu=1.0):
            super().__init__(dt, wx, wu)
            made.append((dt, wx, wu))

    assert Registered.__name__ == "Registered"  # the decorator returns the class
    assert crocus.registered_models()["test_unicycle"] == "A unicycle registered by a test."
    assert list(crocus.registered_models())[:4] == ["unicycle", "lqr", "linear", "cartpole"]

    p = crocus.load_problem(problem_file(tmp_path, "test_unicycle", ", dt: 0.1, wx: 10"))
    assert made == [(0.1, 10, 1.0)]  # one model per phase; `10` arrives as an int
    assert p.T == 20 and p.knot_names == ["Registered"] * 21
    assert p.parallel is False
    with pytest.raises(ValueError, match="Python action models"):
        p.parallel = True

    # The same iterations, cost and states as crocus's Rust unicycle.
    s, r = crocus.DDP(p), crocus.DDP(crocus.load_problem("problems/unicycle.yaml"))
    assert s.solve() and r.solve()
    assert s.iterations == r.iterations
    assert s.cost == pytest.approx(r.cost, rel=1e-12)
    for a, b in zip(s.xs, r.xs):
        np.testing.assert_allclose(a, b, rtol=1e-10, atol=1e-12)
    # problem.solve() uses the file's solver (DDP).
    assert p.solve().name == "DDP"


def test_registration_errors():
    with pytest.raises(ValueError, match="`unicycle` is a built-in model"):
        crocus.register_model("unicycle", Unicycle)
    with pytest.raises(ValueError, match="non-empty word"):
        crocus.register_model("two words", Unicycle)
    with pytest.raises(ValueError, match="the factory must be callable"):
        crocus.register_model("not_callable", 3.0)
    # A name registered again is replaced.
    crocus.register_model("test_replaced", Unicycle, description="first")
    crocus.register_model("test_replaced", Unicycle, description="second")
    assert crocus.registered_models()["test_replaced"] == "second"


def test_a_bad_parameter_is_a_located_error_with_the_python_exception_as_cause(tmp_path):
    crocus.register_model("test_strict", Unicycle)
    with pytest.raises(crocus.ProblemFileError, match=r"model 'test_strict' \(a Python model\): TypeError: .*'dtt'") as e:
        crocus.load_problem(problem_file(tmp_path, "test_strict", ", dtt: 0.1"))
    assert e.value.line == 5 and e.value.column == 12
    assert isinstance(e.value.__cause__, TypeError)

    crocus.register_model("test_not_a_model", lambda: object())
    with pytest.raises(crocus.ProblemFileError, match="needs `nx`"):
        crocus.load_problem(problem_file(tmp_path, "test_not_a_model"))

    with pytest.raises(crocus.ProblemFileError, match="no model named 'test_unknown'.*test_strict"):
        crocus.load_problem(problem_file(tmp_path, "test_unknown"))


def test_an_exception_in_a_registered_model_is_raised_by_solve(tmp_path):
    class Broken(Unicycle):
        def calc_diff(self, data, x, u):
            raise FloatingPointError("broken derivatives")

    crocus.register_model("test_broken", Broken)
    p = crocus.load_problem(problem_file(tmp_path, "test_broken"))
    with pytest.raises(FloatingPointError, match="broken derivatives"):
        crocus.DDP(p).solve()
