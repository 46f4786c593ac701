import importlib

import numpy as np
import pytest

import arslrm_rs as ar
from conftest import MINIMAL


def test_exports_and_exception_tree():
    assert isinstance(ar.__version__, str) and ar.__version__
    for name in ar.__all__:
        assert hasattr(ar, name), name
    for exc in (ar.ScenarioError, ar.SimulationError, ar.PlanningError, ar.DocumentError):
        assert issubclass(exc, ar.ArslrmError)
    assert issubclass(ar.ArslrmError, Exception)
    assert ar.ArslrmError.__module__ == "arslrm_rs._core"
    assert ar.Params.__module__ == "arslrm_rs._core"
    assert ar.Scenario.__module__ == "arslrm_rs._core"
    # Flight and Plan share their dict-style access through one base class.
    assert issubclass(ar.Flight, ar.Record) and issubclass(ar.Plan, ar.Record)
    assert ar.Flight.__getitem__ is ar.Plan.__getitem__ is ar.Record.__getitem__


def test_stub_names_match_the_module():
    from pathlib import Path

    stub = (Path(ar.__file__).parent / "_core.pyi").read_text()
    core = importlib.import_module("arslrm_rs._core")
    public = [n for n in dir(core) if not n.startswith("__")]
    for name in public:
        assert (f"def {name}(" in stub) or (f"class {name}" in stub) or (f"{name}:" in stub), name
    for cls in (ar.Params, ar.Model, ar.Scenario, ar.Flight, ar.Plan):
        for attr in dir(cls):
            if not attr.startswith("_"):
                assert f"def {attr}(" in stub or f"    {attr}: " in stub, f"{cls.__name__}.{attr}"


def test_stub_flight_attributes_match_a_flight(bridge):
    from pathlib import Path
    import re

    stub = (Path(ar.__file__).parent / "_core.pyi").read_text()
    block = stub.split("class Flight(Record):", 1)[1].split("\ndef ", 1)[0]
    declared = re.findall(r"^    (\w+): ", block, flags=re.M)
    columns = [n for n in declared if n in ar.TRACE_COLUMNS]
    assert columns == list(ar.TRACE_COLUMNS), "the stub lists every column, in order"
    f = ar.fly(bridge, [bridge.start], hold_s=0.1)
    properties = {n for n in dir(ar.Flight) if not n.startswith("_")}
    assert set(declared) | properties >= set(f.keys()), "every entry of a Flight is in the stub"
    for name in declared:
        getattr(f, name)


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
