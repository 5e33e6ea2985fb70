"""The package surface: stubs that match the native module, explicit exports, the geometry tour."""

import ast
import inspect
import pathlib
import subprocess
import sys

import searoom
from searoom import _native, geometry

STUB = pathlib.Path(searoom.__file__).with_name("_native.pyi")


def _stub_tree() -> ast.Module:
    return ast.parse(STUB.read_text())


def _stub_top_level_names(tree: ast.Module) -> set[str]:
    names = set()
    for node in tree.body:
        if isinstance(node, ast.FunctionDef | ast.ClassDef):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
    return names - {"__all__"}


def test_stub_names_match_the_module():
    tree = _stub_tree()
    runtime = {n for n in dir(_native) if not n.startswith("__") or n == "__version__"}
    runtime -= {"__all__"}
    stub = {n for n in _stub_top_level_names(tree) if not n.startswith("_Vec") and n != "_F64"}
    assert stub == runtime
    assert set(_native.__all__) == runtime


def test_stub_class_members_match_the_module():
    for node in _stub_tree().body:
        if not isinstance(node, ast.ClassDef) or not hasattr(
            getattr(_native, node.name), "__new__"
        ):
            continue
        cls = getattr(_native, node.name)
        if issubclass(cls, BaseException):
            continue
        stub = {n.name for n in node.body if isinstance(n, ast.FunctionDef)} - {"__new__"}
        runtime = {n for n in vars(cls) if not n.startswith("__")}
        assert stub == runtime, node.name


def test_stubtest_agrees():
    """mypy's stubtest checks names, signatures and defaults against the compiled module."""
    done = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "searoom._native"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert done.returncode == 0, done.stdout + done.stderr


def test_exports():
    assert searoom.__version__ == _native.__version__
    for module in (searoom, geometry):
        for name in module.__all__:
            assert hasattr(module, name), name
    public = {
        n
        for n, obj in vars(geometry).items()
        if not n.startswith("_")
        and (inspect.isfunction(obj) or inspect.isclass(obj))
        and getattr(obj, "__module__", "").startswith("searoom")
        and not (inspect.isclass(obj) and issubclass(obj, BaseException))
    }
    assert public <= set(geometry.__all__)


def test_public_functions_have_docstrings_with_units():
    for name in geometry.__all__:
        obj = getattr(geometry, name)
        if callable(obj) and name != "ConeKind":
            assert obj.__doc__ and len(obj.__doc__) > 20, name
    for name in ("time_to_collision", "cpa", "d_safe", "safe_velocity", "in_vo"):
        doc = getattr(geometry, name).__doc__
        assert "(s)" in doc or "(m)" in doc or "(m/s)" in doc, name


def test_geometry_tour_runs():
    done = subprocess.run(
        [sys.executable, "-m", "searoom.geometry_tour"], capture_output=True, text=True, check=False
    )
    assert done.returncode == 0, done.stderr
    out = done.stdout
    assert "4.133975" in out  # the notes' table
    assert "half-angle 30.0 deg" in out
    assert "-> forbidden" in out and "-> allowed" in out
    assert out.count("intervened=True") == 2 and "infeasible=True" not in out


def test_importing_searoom_does_not_import_stable_baselines3():
    """stable-baselines3 (and torch) come in only with `searoom.sb3`, the home of the
    stable-baselines3 `VecEnv`, which `searoom.vector.SearoomVecEnv` reaches on first use."""
    code = (
        "import sys, searoom, searoom.vector, searoom.evaluation\n"
        "assert 'stable_baselines3' not in sys.modules, 'stable_baselines3 imported'\n"
        "assert 'searoom.sb3' not in sys.modules, 'searoom.sb3 imported'\n"
        "from searoom.vector import SearoomVecEnv\n"
        "import searoom.sb3\n"
        "assert SearoomVecEnv is searoom.sb3.SearoomVecEnv\n"
        "assert SearoomVecEnv.__module__ == 'searoom.sb3'\n"
        "assert SearoomVecEnv.__qualname__ == 'SearoomVecEnv'\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
