import copy
import pickle
import re
from pathlib import Path

import pytest

import arslrm_rs as ar

TABLE_1 = dict(
    m_a=5.0, i_a=0.093, m_b=0.3, lambda_b=0.5, i_b=0.025, m_e=0.05,
    w=1.2, h=0.4, d1=0.41, d3=0.2, r=0.19, l_b=1.0, g=9.81,
)


def test_defaults_are_table_1():
    p = ar.Params()
    assert p.to_dict() == TABLE_1
    for k, v in TABLE_1.items():
        assert getattr(p, k) == v
    assert p.total_mass() == pytest.approx(5.35)
    assert p.xi1() == pytest.approx(0.2)
    assert p.xi2() == pytest.approx(0.125)


def test_kwargs_and_setters():
    p = ar.Params(m_a=4, l_b=1.5)
    assert p.m_a == 4.0 and p.l_b == 1.5 and p.g == 9.81
    p.m_e = 0.1
    assert p.m_e == 0.1
    assert p.xi1() == pytest.approx(0.1 + 0.5 * 0.3)


def test_unknown_kwarg_is_a_type_error():
    with pytest.raises(TypeError, match="mass"):
        ar.Params(mass=3.0)
    with pytest.raises(TypeError, match="m_a"):
        ar.Params(m_a="heavy")
    p = ar.Params()
    with pytest.raises(AttributeError, match="mass"):
        p.mass = 3.0
    with pytest.raises(AttributeError, match="mass"):
        p.mass
    with pytest.raises(TypeError, match="m_a"):
        p.m_a = "heavy"
    assert p == ar.Params()


def test_the_stub_lists_the_core_fields():
    """The .pyi lists the fields for type checkers; the core's VehicleParams is the one list."""
    stub = (Path(ar.__file__).parent / "_core.pyi").read_text()
    block = stub.split("class Params:", 1)[1].split("\nclass ", 1)[0]
    fields = re.findall(r"^    (\w+): float$", block, flags=re.M)
    assert fields == list(ar.Params().to_dict().keys())
    assert set(fields) <= set(dir(ar.Params()))


@pytest.mark.parametrize(
    "kw, field",
    [
        (dict(m_a=float("nan")), "m_a"),
        (dict(lambda_b=1.5), "lambda_b"),
        (dict(r=0.0), "r"),
        (dict(m_e=-1.0), "m_e"),
        (dict(d1=0.0), "d1"),
        (dict(g=float("inf")), "g"),
    ],
)
def test_invalid_values_are_value_errors(kw, field):
    with pytest.raises(ValueError, match=field):
        ar.Params(**kw)
    p = ar.Params()
    (name, value), = kw.items()
    with pytest.raises(ValueError, match=field):
        setattr(p, name, value)
    assert p == ar.Params(), "a refused value leaves the object unchanged"


def test_pickle_copy_repr_round_trip():
    p = ar.Params(m_a=4.5, lambda_b=0.25, l_b=1.25)
    for proto in range(0, pickle.HIGHEST_PROTOCOL + 1):
        q = pickle.loads(pickle.dumps(p, protocol=proto))
        assert q == p and q is not p
        assert q.to_dict() == p.to_dict()
    assert copy.deepcopy(p) == p
    assert copy.copy(p) == p
    assert eval(repr(p), {"Params": ar.Params}) == p
    assert p != ar.Params()


def test_the_drivetrain_is_a_dict_kept_by_every_change():
    d = ar.Params().drivetrain
    assert d == {"rho": 1.225, "rotor_disks": 4, "figure_of_merit": 0.65,
                 "motor_efficiency": 0.85, "arm_efficiency": 0.8, "arm_copper_loss": 0.9}
    p = ar.Params(m_a=4.5, drivetrain={"rho": 1.1, "rotor_disks": 6})
    assert p.drivetrain["rho"] == 1.1 and p.drivetrain["rotor_disks"] == 6
    assert p.drivetrain["figure_of_merit"] == 0.65, "the others keep their defaults"
    assert "drivetrain" not in p.to_dict()
    p.m_a = 4.0
    assert p.drivetrain["rho"] == 1.1, "a change keeps the drivetrain"
    for proto in range(0, pickle.HIGHEST_PROTOCOL + 1):
        assert pickle.loads(pickle.dumps(p, protocol=proto)) == p
    assert eval(repr(p), {"Params": ar.Params}) == p
    assert p != ar.Params(m_a=4.0)
    with pytest.raises(ValueError, match="drivetrain.rho"):
        ar.Params(drivetrain={"rho": -1.0})
    with pytest.raises(TypeError, match="rotor_disk"):
        ar.Params(drivetrain={"rotor_disk": 4})
    with pytest.raises(TypeError, match="drivetrain"):
        ar.Params(drivetrain=1.0)
    with pytest.raises(AttributeError):
        p.drivetrain = {}


def test_model_keeps_its_params():
    p = ar.Params(m_a=3.0)
    m = ar.Model(p)
    p.m_a = 4.0  # the model took a copy
    assert m.params.m_a == 3.0
    assert ar.Model().params == ar.Params()
    assert "Model(Params(" in repr(m)


def test_a_model_pickles_and_copies_as_its_params():
    m = ar.Model(ar.Params(m_a=3.25))
    q, u = (0.1, 2.0, 0.05, 1.0), (0.2, -0.1, 0.0, 0.3)
    for proto in range(0, pickle.HIGHEST_PROTOCOL + 1):
        back = pickle.loads(pickle.dumps(m, protocol=proto))
        assert isinstance(back, ar.Model) and back.params == m.params
        assert (back.mass_matrix(q) == m.mass_matrix(q)).all()
        assert (back.forcing(q, u, 30.0, 0.1, 0.2) == m.forcing(q, u, 30.0, 0.1, 0.2)).all()
    assert copy.copy(m).params == copy.deepcopy(m).params == m.params
