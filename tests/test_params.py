"""moth.model.params: Table A2 values, treatments, overrides, validation; shape checks."""

from __future__ import annotations

import math

import numpy as np
import pytest
from moth.generated import PARAM_NAMES

from moth import dynamics
from moth.model import params

# Table A2 (CGS), typed from the paper.
A_HT, B_HT, A_AB, B_AB = 0.908, 0.5, 1.9, 0.75
RHO_HT, RHO_AB = 0.9, 0.4
L1, L2, L3_SHIFTED = 0.908, 1.9, 0.75
KAPPA, ETA, RHO_AIR, MU_AIR, G = 23000.0, 14075.8, 1.18e-3, 1.86e-4, 980.0


def _mass(rho, a, b):
    return rho * 4 / 3 * math.pi * b**2 * a  # A.26


def _inertia(m, a, b):
    return m * (a**2 + b**2) / 5  # spheroid about a transverse axis (docs/decisions.md §D2)


@pytest.mark.parametrize("treatment", ["fa", "fs", "ua", "us"])
@pytest.mark.parametrize("abdomen", ["regular", "reduced"])
def test_table_A2_values(treatment, abdomen):
    """Masses (A.26), inertias, lengths and constants match Table A2 for all eight groups."""
    p = params(treatment, abdomen)
    scale = 0.1 if abdomen == "reduced" else 1.0
    m1 = _mass(RHO_HT, A_HT, B_HT)
    m2 = _mass(RHO_AB * scale, A_AB, B_AB)
    assert math.isclose(p.m1, m1, rel_tol=1e-14)
    assert math.isclose(p.m2, m2, rel_tol=1e-14)
    assert math.isclose(p.I1, _inertia(m1, A_HT, B_HT), rel_tol=1e-14)
    assert math.isclose(p.I2, _inertia(m2, A_AB, B_AB), rel_tol=1e-14)
    assert p.L1 == L1 and p.L2 == L2
    assert p.L3 == (L3_SHIFTED if treatment in ("fs", "us") else L1)
    assert (p.kappa, p.eta, p.rho_air, p.mu_air, p.g) == (KAPPA, ETA, RHO_AIR, MU_AIR, G)
    assert (p.b1, p.b2) == (B_HT, B_AB)
    assert p.wing_torque == (treatment in ("fa", "fs"))
    # Start θ0 = π/2, φ0 = 3π/2 → β_rest = φ0 − θ0 − π = 0.
    assert abs(p.beta_rest) < 1e-15


def test_spot_values():
    """The numbers themselves: m1 ≈ 0.8558 g, m2 ≈ 1.7907 g (0.1791 g reduced)."""
    assert round(params().m1, 4) == 0.8558
    assert round(params().m2, 4) == 1.7907
    assert round(params(abdomen="reduced").m2, 4) == 0.1791


def test_vector_follows_param_names():
    """Params.vector lists the attributes in generated.PARAM_NAMES order."""
    p = params("us", "reduced", drag=False)
    v = p.vector
    assert v.shape == (len(PARAM_NAMES),) and v.dtype == np.float64
    for i, name in enumerate(PARAM_NAMES):
        assert v[i] == float(getattr(p, name)), name
    assert v[PARAM_NAMES.index("drag")] == 0.0
    assert params().vector[PARAM_NAMES.index("drag")] == 1.0


def test_keyword_overrides():
    """Keyword overrides set fields and derived values; the rest stays at Table A2."""
    p = params("fa", "regular", kappa=1000.0, m1=2.0, L3=0.5, eta=0.0)
    assert p.kappa == 1000.0 and p.m1 == 2.0 and p.L3 == 0.5 and p.eta == 0.0
    assert math.isclose(p.m2, _mass(RHO_AB, A_AB, B_AB), rel_tol=1e-14)
    assert p.vector[PARAM_NAMES.index("kappa")] == 1000.0
    assert p.vector[PARAM_NAMES.index("m1")] == 2.0
    # Changing a density changes the derived mass.
    q = params(rho1=1.8)
    assert math.isclose(q.m1, 2 * params().m1, rel_tol=1e-14)


def test_toml_overrides(tmp_path):
    """A TOML file sets treatment, abdomen and fields; keyword overrides win over it."""
    f = tmp_path / "p.toml"
    f.write_text('treatment = "us"\nabdomen = "reduced"\nkappa = 12345.0\neta = 7.5\ndrag = false\n')
    p = params(toml=f)
    assert p.treatment == "us" and p.abdomen == "reduced"
    assert p.kappa == 12345.0 and p.eta == 7.5 and p.drag is False
    assert p.L3 == L3_SHIFTED
    assert math.isclose(p.m2, _mass(RHO_AB * 0.1, A_AB, B_AB), rel_tol=1e-14)
    q = params(toml=str(f), kappa=1.0)
    assert q.kappa == 1.0 and q.eta == 7.5


@pytest.mark.parametrize("kwargs,field", [
    ({"treatment": "xx"}, "treatment"),
    ({"abdomen": "tiny"}, "abdomen"),
    ({"m1": -1.0}, "m1"),
    ({"L2": -1.0}, "L2"),
    ({"rho2": -0.1}, "rho2"),
    ({"kappa": float("nan")}, "kappa"),
    ({"kapa": 1.0}, "kapa"),
])
def test_bad_input_names_the_field(kwargs, field):
    """Unknown treatment/abdomen/key, negative or NaN values raise ValueError naming the field."""
    with pytest.raises(ValueError, match=field):
        params(**kwargs)


def test_bad_toml_value_names_field_and_file(tmp_path):
    """A bad value in a TOML file raises ValueError naming the field and the file."""
    f = tmp_path / "bad.toml"
    f.write_text("L1 = -2.0\n")
    with pytest.raises(ValueError, match="L1") as exc:
        params(toml=f)
    assert "bad.toml" in str(exc.value)


@pytest.mark.parametrize("fn,args,name,n", [
    ("rhs", (np.zeros(7), np.zeros(4)), "y", 8),
    ("rhs", (np.zeros(8), np.zeros(3)), "u", 4),
    ("jacobian", (np.zeros(7), np.zeros(4)), "y", 8),
    ("jacobian", (np.zeros(8), np.zeros(3)), "u", 4),
    ("forcing", (np.zeros((2, 7)), np.zeros(4)), "y", 8),
    ("power", (np.zeros(8), np.zeros(3)), "u", 4),
    ("energy", (np.zeros(7),), "y", 8),
    ("mass_matrix", (np.zeros(3),), "q", 4),
])
def test_wrong_shapes_raise(fn, args, name, n):
    """Wrong last-axis lengths raise ValueError naming the argument and the expected shape."""
    with pytest.raises(ValueError, match=rf"{name}\b.*\(\.\.\., {n}\)"):
        getattr(dynamics, fn)(*args, params())


def test_params_built_directly_are_validated():
    """A Params made with the dataclass itself is checked as params() checks it."""
    from moth.model import Params

    with pytest.raises(ValueError, match="kappa: expected a non-negative value"):
        Params(kappa=-1.0)
    with pytest.raises(ValueError, match="treatment: expected one of"):
        Params(treatment="xx")


def test_a_keyword_treatment_beats_the_files(tmp_path):
    f = tmp_path / "p.toml"
    f.write_text('treatment = "us"\nabdomen = "reduced"\nkappa = 2300.0\n')
    p = params("fa", toml=f)
    assert (p.treatment, p.abdomen, p.kappa) == ("fa", "reduced", 2300.0)
    assert params(abdomen="regular", toml=f).group == "us-regular"
    assert params(toml=f).group == "us-reduced"
