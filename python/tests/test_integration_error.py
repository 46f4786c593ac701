"""scripts/integration_error.py: the gap between a plan's flight and the
same plan flown at a finer step by RK4 is the integration error: positive
(another step integrates differently), far below a millimetre, smaller for
RK4 at the plan's step than for the plan's RK3, and zero at the plan's own
step and scheme."""

import importlib.util
from pathlib import Path

import arslrm_rs as ar

REPO = Path(__file__).parents[2]
spec = importlib.util.spec_from_file_location("integration_error", REPO / "scripts" / "integration_error.py")
ie = importlib.util.module_from_spec(spec)
spec.loader.exec_module(ie)


def test_the_gap_is_the_integration_error(bridge):
    plan = ar.plan(bridge.with_values({"planner.iterations": 600}), planner="mp-arm", seed=3)
    assert plan.to_json().count('scheme = \\"rk3\\"') == 1
    uav, arm = ie.gaps(plan, 10)
    assert 0 < uav < 1e-6 and 0 < arm < 1e-6, (uav, arm)
    assert ie.gaps(plan, 1, scheme=None) == (0.0, 0.0)
    # RK4 at the plan's step is nearer the fine flight than RK3 is.
    fine = ar.plan(bridge.with_values({"planner.iterations": 600, "sim.scheme": "rk4"}), planner="mp-arm", seed=3)
    uav4, arm4 = ie.gaps(fine, 10)
    assert 0 < uav4 < uav / 10 and 0 < arm4 < arm / 10, (uav4, arm4, uav, arm)
