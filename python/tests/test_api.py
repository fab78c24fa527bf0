"""The package's surface: every public name has a docstring and a type stub,
and the stubs name nothing the module lacks."""

import ast
import inspect
import pathlib

import crocus
import crocus._crocus as native

STUB = pathlib.Path(crocus.__file__).with_name("_crocus.pyi")


def stub_names():
    tree = ast.parse(STUB.read_text())
    top, members = set(), {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef):
            top.add(node.name)
            members[node.name] = {
                n.name for n in node.body if isinstance(n, (ast.FunctionDef, ast.AnnAssign)) and hasattr(n, "name")
            } | {n.target.id for n in node.body if isinstance(n, ast.AnnAssign)}
        elif isinstance(node, ast.FunctionDef):
            top.add(node.name)
        elif isinstance(node, ast.AnnAssign):
            top.add(node.target.id)
    return top, members


def test_every_public_name_is_stubbed_and_documented():
    top, members = stub_names()
    public = {n for n in dir(native) if not n.startswith("_")} | {"__version__"}
    assert public - top == set(), "names without a stub"
    assert {n for n in top if n not in ("ArrayLike", "Array", "FrameRef")} - public == set(), "stubs of missing names"
    pure = {"ActionModel", "ActionData"}  # python/crocus/action.py
    assert set(crocus.__all__) <= public | pure
    for name in pure:
        obj = getattr(crocus, name)
        assert inspect.getdoc(obj), f"{name} has no docstring"
        for n, v in vars(obj).items() if inspect.isclass(obj) else []:
            if not n.startswith("_") and callable(v):
                assert inspect.getdoc(v), f"{name}.{n} has no docstring"
    for name in public - {"__version__"}:
        obj = getattr(native, name)
        assert inspect.getdoc(obj), f"{name} has no docstring"
        if inspect.isclass(obj) and not issubclass(obj, BaseException):
            own = {n for n, v in vars(obj).items() if not n.startswith("_")}
            assert own - members[name] == set(), f"{name}: members without a stub"
            assert members[name] - own - {"__init__"} == set(), f"{name}: stubs of missing members"
            for n in own:
                assert inspect.getdoc(getattr(obj, n)), f"{name}.{n} has no docstring"


def test_solvers_are_solvers():
    for cls in [crocus.DDP, crocus.FDDP, crocus.BoxFDDP, crocus.SQP]:
        assert issubclass(cls, crocus.Solver)
    for e in [crocus.RiskBreakdown, crocus.QuuNotPositiveDefinite, crocus.NonFiniteInitialCost]:
        assert issubclass(e, crocus.SolverError) and issubclass(e, crocus.CrocusError)
