"""`arslrm export` / `Plan.trajectory`: validated plans of all three scenarios,
read back with independent readers (the csv and json modules, numpy), checked
against the plan's own reference columns and hand-worked frame mappings."""

import csv
import io
import json
import math
from pathlib import Path

import numpy as np
import pytest

import arslrm_rs as ar

SCENARIOS = Path(__file__).parents[2] / "scenarios"

# px4_msgs/msg/TrajectorySetpoint.msg (PX4/px4_msgs, main): the fields and
# array lengths, flattened as ulog2csv names them.
PX4_FIELDS = [
    ("timestamp", 1),
    ("position", 3),
    ("velocity", 3),
    ("acceleration", 3),
    ("jerk", 3),
    ("yaw", 1),
    ("yawspeed", 1),
]
PX4_COLUMNS = [n if k == 1 else f"{n}[{i}]" for n, k in PX4_FIELDS for i in range(k)]


def frame_toml(heading, facing, origin=(0.0, 0.0, 0.0), geodetic=None):
    text = f'\n[frame]\nheading_deg = {heading}\nfacing = "{facing}"\norigin_enu_m = {list(origin)}\n'
    if geodetic is not None:
        text += f"geodetic_origin = {list(geodetic)}\n"
    return text


@pytest.fixture(scope="module")
def plans():
    """A validated ADA plan of each scenario, the bridge's in a turned and
    offset frame with a geodetic origin."""
    out = {}
    for name in ["bridge", "corridor", "pipe_rack"]:
        text = (SCENARIOS / f"{name}.toml").read_text()
        if name == "bridge":
            text += frame_toml(30.0, "-x", (100.0, -50.0, 2.0), (37.41, -6.0, 30.0))
        scn = ar.Scenario.from_toml(text, name)
        for seed in range(1, 6):
            p = ar.plan(scn, planner="ada", seed=seed)
            if p.solved and p.execution is not None and not p.execution["collided"]:
                out[name] = (p, text)
                break
        assert name in out, f"no validated ADA plan of {name} in seeds 1-5"
    return out


def frame_axes(heading_deg):
    psi = math.radians(heading_deg)
    x = np.array([math.sin(psi), math.cos(psi), 0.0])
    return x


def test_positions_and_velocities_equal_the_reference_in_the_frame(plans):
    for name, (p, text) in plans.items():
        ref = p.reference
        dt = ref["dt"]
        n = len(ref["t"])
        heading = 30.0 if name == "bridge" else 90.0
        origin = np.array([100.0, -50.0, 2.0]) if name == "bridge" else np.zeros(3)
        x = frame_axes(heading)
        tr = p.trajectory(rate=1.0 / dt, frame="enu", pandas=False)
        assert len(tr["t"]) == n
        assert np.all(np.diff(tr["t"]) > 0)
        # Hand mapping: ENU = origin + q1 * x_axis + q3 * up.
        east = origin[0] + ref["q1"] * x[0]
        north = origin[1] + ref["q1"] * x[1]
        up = origin[2] + ref["q3"]
        for got, want in [(tr["x"], east), (tr["y"], north), (tr["z"], up)]:
            assert np.max(np.abs(got - want)) < 1e-9, name
        for got, want in [
            (tr["vx"], ref["v1"] * x[0]),
            (tr["vy"], ref["v1"] * x[1]),
            (tr["vz"], ref["v3"]),
            (tr["ax"], ref["a1"] * x[0]),
            (tr["az"], ref["a3"]),
        ]:
            assert np.max(np.abs(got - want)) < 1e-9, name
        assert np.max(np.abs(tr["q7"] - ref["q7"])) < 1e-12
        # NED is ENU with north, east swapped and up negated.
        ned = p.trajectory(rate=1.0 / dt, frame="ned", pandas=False)
        assert np.array_equal(ned["x"], tr["y"]) and np.array_equal(ned["y"], tr["x"])
        assert np.array_equal(ned["z"], -tr["z"])
        # The velocity is the derivative of the position: a central difference
        # of the exported positions at 1 kHz agrees to O(h²).
        fine = p.trajectory(rate=1000.0, frame="plane", pandas=False)
        h = 1e-3
        fd = (fine["x"][2:] - fine["x"][:-2]) / (2 * h)
        jerk_max = np.max(np.abs(fine["jx"]))
        assert np.max(np.abs(fd - fine["vx"][1:-1])) < jerk_max * h * h + 1e-9
        fd = (fine["vz"][2:] - fine["vz"][:-2]) / (2 * h)
        assert np.max(np.abs(fd - fine["az"][1:-1])) < 1e-4


def test_the_validated_flight_is_attached_and_clear(plans):
    for name, (p, _) in plans.items():
        tr = p.trajectory(rate=200.0, frame="plane", pandas=False)
        ex = p.execution
        k = min(len(tr["t"]), len(ex["t"]))
        assert np.array_equal(tr["tau_left"][:k], ex["tau_left"][:k])
        assert np.array_equal(tr["clearance"][:k], ex["clearance"][:k])
        # Interpolated between the flight's steps: never below its minimum.
        assert np.nanmin(tr["clearance"]) >= ex["min_clearance"] - 1e-12
        assert not np.any(np.isnan(tr["clearance"]))


def test_px4_csv_matches_trajectory_setpoint(plans):
    p, text = plans["bridge"]
    body = p.export("px4", rate=50.0).decode()
    rows = list(csv.reader(io.StringIO(body)))
    assert rows[0] == PX4_COLUMNS
    data = np.array([[float(c) for c in r] for r in rows[1:]])
    ts = data[:, 0]
    assert np.all(np.diff(ts) > 0) and ts[0] == 0
    assert np.all(ts == np.round(ts))
    ned = p.trajectory(rate=50.0, frame="ned", pandas=False)
    assert np.max(np.abs(ts * 1e-6 - ned["t"])) < 5e-7
    for i, c in enumerate(["x", "y", "z"]):
        assert np.max(np.abs(data[:, 1 + i] - ned[c])) < 1e-12
        assert np.max(np.abs(data[:, 4 + i] - ned["v" + c])) < 1e-12
    # Heading 30°, facing -x: the nose points to 210°, NED yaw -150°.
    assert np.allclose(data[:, 13], math.radians(-150.0), atol=1e-15)
    assert np.all(data[:, 14] == 0.0)
    # The same plan gives the same bytes.
    assert p.export("px4", rate=50.0) == body.encode()


def test_csv_has_every_column_and_geodetic_points(plans):
    p, _ = plans["bridge"]
    rows = list(csv.DictReader(io.StringIO(p.export("csv", rate=20.0).decode())))
    assert {"lat", "lon", "alt", "f3_ff", "t2_ff", "t7_ff", "tau_left", "clearance"} <= set(rows[0])
    # Every row has exactly the header's cells.
    assert all(None not in r and None not in r.values() for r in rows)
    # Lat/lon/alt of the start: the ENU point (east, north, up) from the
    # frame origin 37.41 N, 6.0 W, 30 m, by a flat-Earth hand estimate
    # (good to a few mm over 200 m).
    r = rows[0]
    e, n, u = float(r["east"]), float(r["north"]), float(r["up"])
    lat0, a, f = math.radians(37.41), 6378137.0, 1 / 298.257223563
    e2 = f * (2 - f)
    rn = a / math.sqrt(1 - e2 * math.sin(lat0) ** 2)
    rm = rn * (1 - e2) / (1 - e2 * math.sin(lat0) ** 2)
    assert abs(float(r["lat"]) - (37.41 + math.degrees(n / rm))) < 1e-7
    assert abs(float(r["lon"]) - (-6.0 + math.degrees(e / (rn * math.cos(lat0))))) < 1e-7
    assert abs(float(r["alt"]) - (30.0 + u)) < 0.01


def test_poly_pieces_evaluate_to_the_reference(plans):
    for name, (p, _) in plans.items():
        doc = json.loads(p.export("poly"))
        ref = p.reference
        pieces = doc["pieces"]
        assert pieces[0]["t0"] == 0.0
        assert abs(pieces[-1]["t1"] - ref["t"][-1]) < 1e-9
        t0s = np.array([pc["t0"] for pc in pieces])
        for k in range(0, len(ref["t"]), 7):
            t = ref["t"][k]
            pc = pieces[max(0, np.searchsorted(t0s, t, side="right") - 1)]
            tau = min(max(t - pc["t0"], 0.0), pc["duration"])
            x = np.polyval(pc["plane"]["x"][::-1], tau)
            up = np.polyval(pc["ned"]["down"][::-1], tau)
            assert abs(x - ref["q1"][k]) < 1e-9, (name, k)
            assert abs(-up - (ref["q3"][k] + doc["frame"]["origin_enu_m"][2])) < 1e-9


def test_refusals_and_bad_options(plans, bridge):
    p, _ = plans["corridor"]
    with pytest.raises(ValueError, match="rate"):
        p.trajectory(rate=0.0)
    with pytest.raises(ValueError, match="rate"):
        p.trajectory(rate=float("nan"))
    with pytest.raises(ValueError, match="frame"):
        p.trajectory(frame="ecef")
    with pytest.raises(ValueError, match="format"):
        p.export("kml")
    with pytest.raises(TypeError):
        p.trajectory(50.0)  # keyword-only
    with pytest.raises(TypeError):
        p.risk(10)
    with pytest.raises(TypeError):
        ar.plan(bridge, "ada")
    with pytest.raises(TypeError):
        ar.tau_ceiling(0.3, 0.19, 6.9, 0.04)
    # A plan whose flight collided is refused, unless asked.
    for seed in range(1, 30):
        q = ar.plan(bridge, planner="mp-arm", seed=seed)
        if q.execution is not None and q.execution["collided"]:
            break
    else:
        pytest.fail("no colliding MP-ARM plan in seeds 1-29")
    with pytest.raises(ValueError, match="execution"):
        q.trajectory()
    tr = q.trajectory(unsafe_ok=True, pandas=False)
    assert np.isnan(tr["clearance"][-1])


def test_bad_frame_tables_name_the_field(minimal_text):
    for table, field in [
        ('[frame]\nheading_deg = 400.0\n', "frame.heading_deg"),
        ('[frame]\nfacing = "up"\n', "facing"),
        ("[frame]\ngeodetic_origin = [91.0, 0.0, 0.0]\n", "frame.geodetic_origin"),
        ("[frame]\norigin = [0.0, 0.0, 0.0]\n", "origin"),
    ]:
        with pytest.raises(ar.ScenarioError, match=field):
            ar.Scenario.from_toml(minimal_text + table, "unit")


def read_mcap(data):
    """Every message of an MCAP file, decoded by the PyPI readers (mcap,
    mcap-ros2-support): topic -> [(log_time, schema name, message)]."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out = {}
    reader = make_reader(io.BytesIO(data), validate_crcs=True, decoder_factories=[DecoderFactory()])
    assert reader.get_header().profile == "ros2"
    for schema, channel, message, decoded in reader.iter_decoded_messages():
        assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
        out.setdefault(channel.topic, []).append((message.log_time, schema.name, decoded))
    for topic, msgs in out.items():
        times = [m[0] for m in msgs]
        assert all(b > a for a, b in zip(times, times[1:])), topic
    return out


def test_ros2_mcap_decodes_and_equals_the_reference(plans):
    for name, (p, _) in plans.items():
        data = p.export("ros2", rate=50.0)
        assert data == p.export("ros2", rate=50.0), "same plan, same bytes"
        msgs = read_mcap(data)
        assert set(msgs) == {
            "/arslrm/uav_trajectory",
            "/arslrm/arm_trajectory",
            "/arslrm/scene",
            "/arslrm/vehicle",
        }, name
        enu = p.trajectory(rate=50.0, frame="enu", pandas=False)
        (_, schema, uav), = msgs["/arslrm/uav_trajectory"]
        assert schema == "trajectory_msgs/msg/MultiDOFJointTrajectory"
        assert uav.header.frame_id == "map" and len(uav.points) == len(enu["t"])
        pos = np.array([[q.transforms[0].translation.x, q.transforms[0].translation.y,
                         q.transforms[0].translation.z] for q in uav.points])
        vel = np.array([[q.velocities[0].linear.x, q.velocities[0].linear.y,
                         q.velocities[0].linear.z] for q in uav.points])
        t = np.array([q.time_from_start.sec + 1e-9 * q.time_from_start.nanosec for q in uav.points])
        assert np.max(np.abs(t - enu["t"])) < 1e-9
        assert np.max(np.abs(pos - np.c_[enu["x"], enu["y"], enu["z"]])) < 1e-9, name
        assert np.max(np.abs(vel - np.c_[enu["vx"], enu["vy"], enu["vz"]])) < 1e-9, name
        # Unit quaternions, level at zero feed-forward pitch.
        quat = np.array([[q.transforms[0].rotation.x, q.transforms[0].rotation.y,
                          q.transforms[0].rotation.z, q.transforms[0].rotation.w] for q in uav.points])
        assert np.allclose(np.sum(quat**2, axis=1), 1.0, atol=1e-12)
        (_, schema, arm), = msgs["/arslrm/arm_trajectory"]
        assert schema == "trajectory_msgs/msg/JointTrajectory"
        assert np.max(np.abs(np.array([q.positions[0] for q in arm.points]) - enu["q7"])) < 1e-12
        assert np.max(np.abs(np.array([q.effort[0] for q in arm.points]) - enu["t7_ff"])) < 1e-12
        # The vehicle at every instant of the validated flight; the scene
        # with the obstacles (two caps and the sides of each) and both paths.
        assert len(msgs["/arslrm/vehicle"]) == len(enu["t"])
        (_, schema, first) = msgs["/arslrm/scene"][0]
        assert schema == "foxglove_msgs/msg/SceneUpdate"
        ids = [e.id for e in first.entities]
        assert ids == ["obstacles", "paths"]
        tris = first.entities[0].triangles[0].points
        assert len(tris) % 3 == 0 and len(tris) > 0
        veh = msgs["/arslrm/vehicle"][0][2].entities[0]
        assert len(veh.cylinders) == 4 and len(veh.cubes) == 1 and len(veh.lines) == 1


def test_px4_mcap_carries_the_same_setpoints_in_float32(plans):
    p, _ = plans["bridge"]
    msgs = read_mcap(p.export("px4", rate=50.0, mcap=True))
    sp = msgs["/fmu/in/trajectory_setpoint"]
    assert sp[0][1] == "px4_msgs/msg/TrajectorySetpoint"
    rows = list(csv.reader(io.StringIO(p.export("px4", rate=50.0).decode())))[1:]
    assert len(sp) == len(rows)
    for (log_time, _, m), r in zip(sp, rows):
        assert m.timestamp == int(r[0]) and log_time == 1000 * int(r[0])
        want = np.array([float(c) for c in r[1:13]], dtype=np.float32)
        got = np.array(list(m.position) + list(m.velocity) + list(m.acceleration) + list(m.jerk),
                       dtype=np.float32)
        assert np.array_equal(got, want)
        assert np.float32(m.yaw) == np.float32(float(r[13]))


def test_typed_results_keep_item_access_pickle_and_go_to_pandas(plans):
    import pickle

    import pandas as pd

    p, _ = plans["corridor"]
    ex = p.execution
    assert isinstance(ex, ar.Execution)
    assert ex["collided"] is ex.collided is False and ex.outcome == "completed"
    assert ex.min_clearance == ex["min_clearance"] and ex.duration == ex["duration"]
    df = ex.to_pandas()
    assert list(df.columns) == list(ar.TRACE_COLUMNS) and len(df) == len(ex["t"])
    back = pickle.loads(pickle.dumps(ex))
    assert isinstance(back, ar.Execution) and np.array_equal(back["q1"], ex["q1"])
    r = p.risk(runs=8, seed=3)
    assert isinstance(r, ar.Risk)
    assert r["risk"]["probability"] == r.probability == r.collisions / r.runs
    assert r.runs == 8 and len(r.flights) == 8 and r.interval[0] <= r.probability <= r.interval[1]
    rf = r.to_pandas()
    assert len(rf) == 8 and {"index", "collided", "min_clearance"} <= set(rf.columns)
    back = pickle.loads(pickle.dumps(r))
    assert isinstance(back, ar.Risk) and back.to_dict() == r.to_dict()
    # A flight's columns as a DataFrame, and pandas' own round trip of it.
    f = p.replay()
    fd = f.to_pandas()
    assert np.array_equal(fd["q3"].to_numpy(), f["q3"])
    assert pd.read_pickle(io.BytesIO(pickle.dumps(fd))).equals(fd)
