import pickle

import numpy as np
import pytest

import arslrm_rs as ar
from conftest import BRIDGE


def line_of(text: str, needle: str) -> int:
    return text.splitlines().index(needle) + 1


def test_bridge_properties(bridge):
    assert bridge.name == "bridge"
    assert bridge.origin == str(BRIDGE)
    assert bridge.safety_margin == 0.2
    assert bridge.limits == {"x": (-1.5, 8.5), "z": (6.4, 12.0)}
    names = [o["name"] for o in bridge.obstacles]
    assert names == ["deck", "pillar", "ground"]
    assert bridge.obstacles[0]["polygon"] == [(-3.0, 8.0), (6.0, 8.0), (6.0, 9.0), (-3.0, 9.0)]
    assert bridge.start == (1.5, 10.0, 0.0)
    assert bridge.goal == {"point": (0.4, 7.6), "tolerance": 0.1}
    assert bridge.vehicle == ar.Params()
    assert bridge.planner["iterations"] == 2000
    assert "p1" not in bridge.planner and "ensemble" not in bridge.planner
    assert bridge.objective == {"p1": 1.0, "p2": 1.0, "arm_travel_weight": 1.0, "p_time": 0.0,
                                "energy_model": "rotor_power"}
    assert bridge.ensemble == {"members": 8, "buffer": 0.05, "nominal_buffer": 0.0, "corners": 0}
    assert bridge.vehicle.drivetrain["rho"] == 1.225
    assert bridge.sim["dt"] == 0.005
    assert bridge.aero["k2_unit"] == "cm"
    assert bridge.controller["rate_hz"] == 200.0
    assert "bridge" in repr(bridge)


def test_to_toml_round_trip(bridge):
    text = bridge.to_toml()
    back = ar.Scenario.from_toml(text, origin="resolved.toml")
    assert back.origin == "resolved.toml"
    assert back.to_toml() == text
    assert back.obstacles == bridge.obstacles
    clone = pickle.loads(pickle.dumps(bridge))
    assert clone.to_toml() == text and clone.origin == bridge.origin


def test_from_toml_default_origin(minimal_text):
    s = ar.Scenario.from_toml(minimal_text)
    assert s.origin == "<string>" and s.name == "unit"
    with pytest.raises(ar.ScenarioError, match=r"^<string>:"):
        ar.Scenario.from_toml(minimal_text.replace("tolerance = 0.05", "tolerance = -1.0"))


def test_missing_file(tmp_path):
    path = tmp_path / "nope.toml"
    with pytest.raises(ar.ScenarioError, match="nope.toml") as e:
        ar.Scenario.load(path)
    assert isinstance(e.value, ar.ArslrmError)
    assert e.value.line is None


def test_nan_in_vehicle_names_field_and_line(tmp_path, minimal_text):
    text = minimal_text + "\n[vehicle]\nm_b = 0.3\nm_a = nan\n"
    path = tmp_path / "nan.toml"
    path.write_text(text)
    line = line_of(text, "m_a = nan")
    with pytest.raises(ar.ScenarioError) as e:
        ar.Scenario.load(str(path))
    msg = str(e.value)
    assert f"{path}:{line}" in msg
    assert "vehicle.m_a" in msg and "finite" in msg
    assert e.value.field == "vehicle.m_a" and e.value.line == line
    assert e.value.origin == str(path)


def test_unknown_key_names_key_and_line(tmp_path, minimal_text):
    text = minimal_text.replace("q3 = 2.0", "q3 = 2.0\nq9 = 1.0")
    path = tmp_path / "unknown.toml"
    path.write_text(text)
    line = line_of(text, "q9 = 1.0")
    with pytest.raises(ar.ScenarioError) as e:
        ar.Scenario.load(path)
    msg = str(e.value)
    assert "q9" in msg
    assert f"{path}:{line}:" in msg
    assert e.value.line == line


def test_a_moved_key_names_its_new_place(minimal_text):
    text = minimal_text + "\n[planner]\nenergy_model = \"mechanical_work\"\n"
    line = line_of(text, 'energy_model = "mechanical_work"')
    with pytest.raises(ar.ScenarioError,
                       match=rf"^t\.toml:{line}: planner\.energy_model: moved to objective\.energy_model"):
        ar.Scenario.from_toml(text, origin="t.toml")
    text = minimal_text + "\n[objective]\nenergy_model = \"mechanical_work\"\n[vehicle.drivetrain]\nrho = 1.0\n"
    s = ar.Scenario.from_toml(text, origin="t.toml")
    assert s.objective["energy_model"] == "mechanical_work"
    assert s.vehicle.drivetrain["rho"] == 1.0


def test_invalid_vehicle_value_and_syntax_error(tmp_path, minimal_text):
    text = minimal_text + "\n[vehicle]\nlambda_b = 1.5\n"
    with pytest.raises(ar.ScenarioError, match=r"t\.toml:\d+: vehicle\.lambda_b"):
        ar.Scenario.from_toml(text, "t.toml")
    with pytest.raises(ar.ScenarioError, match=r"t\.toml:4:"):
        ar.Scenario.from_toml(minimal_text.replace("[limits]", "[limits"), "t.toml")
    bad = minimal_text.replace("q1 = -3.0", "q1 = 4.9")  # start leaves the limits
    with pytest.raises(ar.ScenarioError, match="start"):
        ar.Scenario.from_toml(bad, "t.toml")


def test_tau_map_shape_and_values(bridge):
    m = bridge.tau_map()
    x, z, tau = m["x"], m["z"], m["tau"]
    assert tau.shape == (len(z), len(x)) and tau.dtype == np.float64
    assert x[0] == pytest.approx(-1.5) and x[-1] >= 8.5 - 1e-9
    assert z[0] == pytest.approx(6.4) and z[-1] >= 12.0 - 1e-9
    finite = tau[np.isfinite(tau)]
    assert np.isnan(tau).any(), "the band next to the deck is non-flyable"
    assert finite.min() >= 1.0 - 1e-12
    # Far above the deck tau tends to 1.
    top = tau[-1][np.isfinite(tau[-1])]
    assert np.all(np.abs(top - 1.0) < 0.01)
    # The map samples agree with the exact evaluation where flyable.
    for j in range(0, len(z), 9):
        for i in range(0, len(x), 13):
            e = bridge.tau_at(x[i], z[j])
            if e["non_flyable"]:
                assert np.isnan(tau[j, i])
            else:
                assert tau[j, i] == pytest.approx(e["tau"], abs=1e-3)
    flat = bridge.tau_map(aero=False)["tau"]
    assert np.all(flat == 1.0)


def test_tau_at_under_the_deck(bridge):
    # 0.3 m under the deck soffit (z = 8): the ceiling effect.
    s = bridge.tau_at(2.0, 7.7)
    assert s["non_flyable"] is False
    k2 = 0.03782
    assert s["tau_above"] == pytest.approx(1 / (1 - (0.19 / (0.3 + k2)) ** 2 / 6.924), rel=1e-9)
    assert s["tau"] == pytest.approx(s["tau_below"] * s["tau_above"])
    assert bridge.tau_at(2.0, 7.98)["non_flyable"] is True
    with pytest.raises(ValueError, match="x"):
        bridge.tau_at(float("nan"), 7.0)


def test_clearance_and_collision(bridge):
    start = [1.5, 10.0, 0.0, 0.0]
    # Body box bottom at 9.8, deck top at 9.0.
    assert bridge.clearance(start) == pytest.approx(0.8, abs=1e-9)
    assert not bridge.is_collision(start)
    assert bridge.is_collision([1.5, 9.3, 0.0, 0.0])
    assert bridge.is_collision([1.5, 13.0, 0.0, 0.0]), "outside the limits"
    with pytest.raises(ValueError):
        bridge.clearance([1.5, 10.0, 0.0])
    with pytest.raises(ValueError):
        bridge.is_collision([1.5, float("nan"), 0.0, 0.0])


def test_state_and_motion_checks_are_mp_arm_s(bridge):
    """Scenario.state_valid / motion_valid are the planner's own checks: the
    level footprint, and an edge checked at planner.resolution of travel."""
    import math
    import random

    rng = random.Random(5)
    lim = bridge.limits
    l_b = bridge.vehicle.l_b
    res = bridge.planner["resolution"]

    def state(x, z, q7):
        return not bridge.is_collision((x, z, 0.0, q7))

    def rand():
        return (rng.uniform(*lim["x"]), rng.uniform(*lim["z"]), rng.uniform(-math.pi, math.pi))

    for _ in range(300):
        q = rand()
        assert bridge.state_valid(q) == state(*q)
    agree = valid = 0
    for _ in range(300):
        a = rand()
        b = (a[0] + rng.uniform(-1.5, 1.5), a[1] + rng.uniform(-1.5, 1.5), rng.uniform(-math.pi, math.pi))
        # The same edge resampled here: n steps over position + l_b x arm angle (short way).
        d7 = ar.wrap_angle(b[2] - a[2])
        dx, dz = b[0] - a[0], b[1] - a[1]
        n = max(1, math.ceil((math.hypot(dx, dz) + abs(d7) * l_b) / res))
        want = all(state(a[0] + i / n * dx, a[1] + i / n * dz, a[2] + i / n * d7)
                   for i in range(n + 1))
        got = bridge.motion_valid(a, b)
        agree += got == want
        valid += got
    assert agree == 300
    assert 0 < valid < 300, "the sample has valid and invalid edges"
    # Through the deck is invalid; a short hop in free air under it is valid.
    assert not bridge.motion_valid((1.5, 10.0, 0.0), (1.5, 7.0, 0.0))
    assert bridge.motion_valid((1.5, 10.0, 0.0), (3.0, 10.0, 0.0))
    # Every edge of an MP-ARM plan passes.
    p = ar.plan(bridge, planner="mp-arm", seed=1, execute=False)
    w = p["planning"]["waypoints"]
    assert len(w) >= 2
    assert all(bridge.motion_valid(u, v) for u, v in zip(w, w[1:]))
    with pytest.raises(ValueError, match=r"a\[0\]"):
        bridge.motion_valid((float("nan"), 10.0, 0.0), (1.0, 10.0, 0.0))


def test_with_values_takes_numpy_scalars_and_names_fields_not_lines(bridge):
    import numpy as np

    s = bridge.with_values({
        "planner.iterations": np.int64(300),
        "planner.smooth": np.bool_(False),
        "safety_margin": np.float32(0.25),
        "goal.point": np.array([6.5, 9.0]),
    })
    toml = s.to_toml()
    assert "iterations = 300\n" in toml and "smooth = false\n" in toml
    assert s.safety_margin == 0.25 and s.goal["point"] == (6.5, 9.0)
    assert s.origin == f"{bridge.origin} (with_values)"
    assert s.with_values({"aero.k1": 6.0}).origin == s.origin, "said once"
    assert s.with_values({"aero.k1": 6.0}, origin="sweep 3").origin == "sweep 3"
    for change, field in [
        ({"planner.iterations": 300.5}, "planner.iterations"),
        ({"planner.smooth": 1}, "planner.smooth"),
        ({"aero.k9": 1.0}, "aero.k9"),
    ]:
        with pytest.raises(ar.ScenarioError) as e:
            bridge.with_values(change)
        assert e.value.field == field, str(e.value)
        assert str(e.value).startswith(f"{bridge.origin} (with_values): {field}: "), str(e.value)
