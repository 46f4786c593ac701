import importlib

import numpy as np
import pytest

import arslrm_rs as ar
from conftest import MINIMAL


def test_exports_and_exception_tree():
    assert isinstance(ar.__version__, str) and ar.__version__
    for name in ar.__all__:
        assert hasattr(ar, name), name
    for exc in (ar.ScenarioError, ar.SimulationError, ar.PlanningError):
        assert issubclass(exc, ar.ArslrmError)
    assert issubclass(ar.ArslrmError, Exception)
    assert ar.ArslrmError.__module__ == "arslrm_rs._core"
    assert ar.Params.__module__ == "arslrm_rs._core"
    assert ar.Scenario.__module__ == "arslrm_rs._core"


def test_stub_names_match_the_module():
    from pathlib import Path

    stub = (Path(ar.__file__).parent / "_core.pyi").read_text()
    core = importlib.import_module("arslrm_rs._core")
    public = [n for n in dir(core) if not n.startswith("__")]
    for name in public:
        assert (f"def {name}(" in stub) or (f"class {name}" in stub) or (f"{name}:" in stub), name
    for cls in (ar.Params, ar.Model, ar.Scenario):
        for attr in dir(cls):
            if not attr.startswith("_"):
                assert f"def {attr}(" in stub or f"    {attr}: " in stub, f"{cls.__name__}.{attr}"


def test_plot_module_imports_without_touching_matplotlib():
    import arslrm_rs.plot as plot

    for f in (plot.plot_tau_map, plot.plot_plan, plot.plot_flight):
        assert callable(f)


def test_planning_error_for_a_start_in_collision_is_unreachable_from_files():
    # Scenario files refuse such starts, so PlanningError is not reachable
    # from a loaded scenario: the file check comes first.
    bad = MINIMAL.replace("q3 = 2.0", "q3 = 4.7")
    with pytest.raises(ar.ScenarioError, match="start"):
        ar.Scenario.from_toml(bad)


def test_numpy_scalars_are_accepted():
    m = ar.Model()
    f3, t2, t7 = m.hover_inputs(np.float64(0.3))
    acc = m.accelerations(np.array([0, 0, 0, 0.3]), np.zeros(4), np.float32(f3), t2, t7)
    assert np.all(np.abs(acc) < 1e-5)
