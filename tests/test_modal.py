"""Modal analysis (issue 4): linearisation, eigenproblem, closed form, CLI."""

from __future__ import annotations

import importlib.util
import json
import math

import numpy as np
import pytest
from moth.generated import dynamics as gdyn

from moth import cli
from moth.modal import analysis as modal
from moth.model import params

POSE = (math.pi / 4, 5 * math.pi / 4)


def _central(fun, x0, h):
    """Jacobian of fun at x0 by central differences, columns = components of x0."""
    f0 = np.asarray(fun(x0))
    out = np.zeros((f0.size, x0.size))
    for j in range(x0.size):
        dx = np.zeros_like(x0)
        dx[j] = h
        out[:, j] = (np.asarray(fun(x0 + dx)) - np.asarray(fun(x0 - dx))) / (2 * h)
    return out


# A smooth drag regime (v_eps = 1 cm/s) so central differences in the velocities
# are meaningful at rest; the default v_eps = 1e-9 makes ẋ|ẋ|/|v| kink at 0.
@pytest.mark.parametrize("abdomen", ["regular", "reduced"])
@pytest.mark.parametrize("thrust", [False, True])
def test_matrices_equal_central_differences(abdomen, thrust):
    p = params("fs", abdomen, v_eps=1.0)
    lm = modal.linear_model(p, *POSE, thrust=thrust)
    pv = p.vector
    y0, u0 = lm.op.state, lm.op.u
    assert np.allclose(lm.M, gdyn.mass_matrix(y0[:4], pv), rtol=0, atol=1e-14)
    assert np.allclose(lm.M, lm.M.T)

    def f_of_q(q):
        return gdyn.forcing(np.concatenate([q, y0[4:]]), u0, pv)

    def f_of_qd(qd):
        return gdyn.forcing(np.concatenate([y0[:4], qd]), u0, pv)

    def f_of_u(u):
        return gdyn.forcing(y0, u, pv)

    K_fd = -_central(f_of_q, y0[:4].copy(), 1e-6)
    C_fd = -_central(f_of_qd, y0[4:].copy(), 1e-6)
    B_fd = _central(f_of_u, u0.copy(), 1e-6)
    scale = np.max(np.abs(lm.K))
    assert np.allclose(lm.K, K_fd, rtol=0, atol=1e-6 * scale)
    assert np.allclose(lm.K_partial, K_fd, rtol=0, atol=1e-6 * scale)  # the stated convention
    assert np.allclose(lm.C, C_fd, rtol=0, atol=1e-6 * np.max(np.abs(lm.C)))
    assert np.allclose(lm.B, B_fd, rtol=0, atol=1e-6 * max(np.max(np.abs(lm.B)), 1.0))
    # The gravity terms are in K: K_θθ = κ − m1 g L1 sin θ, K_φφ = κ − m2 g L2 sin φ.
    assert lm.K[2, 2] == pytest.approx(p.kappa - p.m1 * p.g * p.L1 * math.sin(POSE[0]))
    assert lm.K[3, 3] == pytest.approx(p.kappa - p.m2 * p.g * p.L2 * math.sin(POSE[1]))
    # State space
    Minv = np.linalg.inv(lm.M)
    assert np.allclose(lm.A[4:, :4], -Minv @ lm.K)
    assert np.allclose(lm.A[4:, 4:], -Minv @ lm.C)
    assert np.allclose(lm.A[:4, 4:], np.eye(4)) and not lm.A[:4, :4].any()
    assert np.allclose(lm.Bss[4:], Minv @ lm.B) and not lm.Bss[:4].any()


def test_consistent_k_is_derivative_of_full_residual():
    """K_consistent = ∂/∂q [M(q) q̈₀ − f(q, 0, u₀)] with q̈₀ held fixed."""
    p = params("fa", "regular")
    lm = modal.linear_model(p, *POSE, k_convention="consistent")
    pv, y0, u0, qdd0 = p.vector, lm.op.state, lm.op.u, lm.op.qdd0

    def residual(q):
        y = np.concatenate([q, y0[4:]])
        return gdyn.mass_matrix(q, pv) @ qdd0 - gdyn.forcing(y, u0, pv)

    K_fd = _central(residual, y0[:4].copy(), 1e-6)
    assert np.allclose(lm.K, K_fd, rtol=0, atol=1e-6 * np.max(np.abs(lm.K)))
    # In free fall (no thrust) the inertial term cancels gravity: only the spring is left.
    spring = p.kappa * np.array([[1.0, -1.0], [-1.0, 1.0]])
    assert np.allclose(lm.K[2:, 2:], spring, rtol=0, atol=1e-6 * p.kappa)
    assert np.allclose(lm.op.qdd0, [0.0, -p.g, 0.0, 0.0], atol=1e-8)


def test_operating_point_thrust():
    p = params("fs", "regular")
    op = modal.operating_point(*POSE, thrust=True, params=p)
    assert op.u[0] == pytest.approx((p.m1 + p.m2) * p.g)
    assert POSE[0] + op.u[1] == pytest.approx(math.pi / 2)
    # the weight is balanced: no net vertical force on the whole body
    assert op.forcing[1] == pytest.approx(0.0, abs=1e-9)
    assert not op.equilibrium  # the moment F L3 sin α is not balanced
    free = modal.operating_point(*POSE, params=p)
    assert np.allclose(free.u, 0) and free.spring_deflection == pytest.approx(0.0)


@pytest.mark.parametrize("abdomen", ["regular", "reduced"])
@pytest.mark.parametrize("thrust", [False, True])
def test_eigenpairs_satisfy_generalized_problem(abdomen, thrust):
    lm = modal.linear_model(params("fa", abdomen), *POSE, thrust=thrust)
    m = modal.undamped_modes(lm)
    assert len(m.frequencies_hz) == 4
    assert np.all(np.diff(m.omega2) >= 0)  # ascending
    scale = np.linalg.norm(lm.K, 2)
    true = [k for k in range(4) if not m.generalized[k]]
    for k in range(4):
        v = m.shapes[:, k]
        assert np.conj(v) @ lm.M @ v == pytest.approx(1.0)
        if m.generalized[k]:
            # Jordan chain at ω² = 0: M⁻¹K v lies in the span of the true rigid eigenvectors
            assert m.defective and m.kinds[k] == "rigid"
            w = np.linalg.solve(lm.M, lm.K @ v)
            N = m.shapes[:, [j for j in true if m.kinds[j] == "rigid"]]
            coef, *_ = np.linalg.lstsq(N, w, rcond=None)
            assert np.linalg.norm(w - N @ coef) <= 1e-8 * np.linalg.norm(w)
            assert np.linalg.norm(w) > 0
            continue
        r = (lm.K - m.omega2_raw[k] * lm.M) @ v
        assert np.linalg.norm(r) <= 1e-8 * scale * np.linalg.norm(v)
    if thrust:
        # body-fixed thrust = weight: the rigid tilt θ = φ becomes neutral (Jordan chain)
        assert m.defective and m.kinds.count("rigid") == 3
        g = m.shapes[:, m.generalized.index(True)]
        assert g[2] == pytest.approx(g[3])
    # translations never appear in K: at least two rigid modes
    assert m.kinds.count("rigid") >= 2
    # signed frequency convention, never silently |ω²|
    for f, w2, kind in zip(m.frequencies_hz, m.omega2, m.kinds):
        if kind == "unstable":
            assert w2 < 0 and f == pytest.approx(-math.sqrt(-w2) / (2 * math.pi))
        elif kind == "oscillatory":
            assert w2 > 0 and f == pytest.approx(math.sqrt(w2) / (2 * math.pi))


def test_reduced_abdomen_has_unstable_gravity_mode():
    m = modal.undamped_modes(modal.linear_model(params("fa", "reduced")))
    assert m.kinds[m.lowest_nonzero] == "unstable"
    assert m.lowest_nonzero_hz < 0


def test_eigenvalues_match_inverse_form():
    """eig(K, M) equals eig(M⁻¹K) (A.36b–A.37b)."""
    lm = modal.linear_model(params("fa", "regular"))
    m = modal.undamped_modes(lm)
    direct = np.sort(np.linalg.eigvals(np.linalg.solve(lm.M, lm.K)).real)
    assert np.allclose(np.sort(m.omega2), direct, rtol=1e-9, atol=1e-6)


@pytest.mark.parametrize("abdomen", ["regular", "reduced"])
@pytest.mark.parametrize("formula", ["spheroid", "paper"])
def test_closed_form_two_inertias_on_a_spring(abdomen, formula):
    """Gravity off, joint pinned: ω² = κ (J1 + J2) / (J1 J2), J_k = I_k + m_k L_k²."""
    p = params("fa", abdomen, g=1e-12, inertia_formula=formula)
    lm = modal.linear_model(p, *POSE)
    locked = modal.modes_of(lm.M[2:, 2:], lm.K[2:, 2:], names=("theta", "phi"))
    J1 = p.I1 + p.m1 * p.L1**2
    J2 = p.I2 + p.m2 * p.L2**2
    # Independent check of the closed form: J1 θ̈ = κ (φ − θ), J2 φ̈ = −κ (φ − θ), so
    # the flexion β = φ − θ obeys β̈ = −κ (1/J1 + 1/J2) β, and J1 θ + J2 φ is conserved.
    w2 = p.kappa * (J1 + J2) / (J1 * J2)
    assert w2 == pytest.approx(p.kappa * (1 / J1 + 1 / J2))
    assert locked.kinds == ("rigid", "oscillatory")
    assert locked.omega2[1] == pytest.approx(w2, rel=1e-10)
    assert locked.frequencies_hz[1] == pytest.approx(math.sqrt(w2) / (2 * math.pi), rel=1e-10)
    # the rigid mode is the joint rotation θ = φ, the flexion mode keeps J1 θ + J2 φ = 0
    v0, v1 = locked.shapes[:, 0], locked.shapes[:, 1]
    assert v0[0] == pytest.approx(v0[1])
    assert J1 * v1[0] + J2 * v1[1] == pytest.approx(0.0, abs=1e-12)
    # the locked M block is diag(J1, J2)
    assert np.allclose(lm.M[2:, 2:], np.diag([J1, J2]))


def test_python_control_poles_equal_numpy_eigenvalues():
    for abdomen in ("regular", "reduced"):
        lm = modal.linear_model(params("fa", abdomen))
        d = modal.damped_modes(lm)
        ref = np.linalg.eigvals(lm.A)
        scale = np.max(np.abs(ref))
        assert len(d.poles) == 8
        for z in d.poles:
            assert np.min(np.abs(ref - z)) <= 1e-9 * scale
        for z in ref:
            assert np.min(np.abs(d.poles - z)) <= 1e-9 * scale
        finite = d.wn > 0
        assert np.allclose(d.wn, np.abs(d.poles))
        assert np.allclose(d.zeta[finite], -d.poles.real[finite] / d.wn[finite])


def test_bode_matches_transfer_function():
    lm = modal.linear_model(params("fa", "regular"))
    omega = 2 * math.pi * np.array([0.5, 2.0, 10.0, 100.0])
    b = modal.bode(lm, "tau_abdo", "theta", omega=omega)
    for w, mag in zip(omega, b.magnitude):
        s = 1j * w
        q = np.linalg.solve(s**2 * lm.M + s * lm.C + lm.K, lm.B[:, 2])
        assert mag == pytest.approx(abs(q[2]), rel=1e-8)
    with pytest.raises(ValueError, match="input"):
        modal.bode(lm, "thrust", "theta")
    with pytest.raises(ValueError, match="output"):
        modal.bode(lm, "tau_abdo", "psi")


@pytest.mark.parametrize("field,kwargs", [
    ("theta", {"theta": float("nan")}),
    ("phi", {"phi": float("inf")}),
    ("theta", {"theta": "pi/4"}),
])
def test_bad_pose_is_value_error(field, kwargs):
    with pytest.raises(ValueError, match=field):
        modal.linear_model(params(), **kwargs)
    with pytest.raises(ValueError, match=field):
        modal.operating_point(**kwargs)


def test_bad_treatment_and_convention():
    with pytest.raises(ValueError, match="treatment"):
        modal.report(params("xx"))
    with pytest.raises(ValueError, match="k_convention"):
        modal.linear_model(params(), k_convention="full")
    with pytest.raises(ValueError, match="params"):
        modal.linear_model({"kappa": 1.0})


def test_sensitivity_rows():
    rows = modal.sensitivity(params())
    assert len(rows) == 3 * 2 * 2 * 2 + 4
    base = [r for r in rows if r["variant"] == "recipe" and r["abdomen"] == "regular"
            and r["inertia_formula"] == "spheroid" and r["kappa_factor"] == 1.0
            and not r["thrust"]]
    assert len(base) == 1
    lm = modal.linear_model(params())
    assert base[0]["lowest_nonzero_hz"] == pytest.approx(
        modal.undamped_modes(lm).lowest_nonzero_hz)


@pytest.fixture
def cli_main(monkeypatch):
    # Only the registered command modules that exist in this tree (others may be in flight).
    present = [m for m in cli.COMMANDS if importlib.util.find_spec(m) is not None]
    assert "moth.commands.modes" in present
    monkeypatch.setattr(cli, "COMMANDS", present)
    return cli.main


KEYS = {"frequencies_hz", "lowest_nonzero_hz", "paper_hz", "M", "C", "K", "params",
        "damped", "assumptions", "sensitivity"}


def test_cli_json(cli_main, capsys):
    assert cli_main(["modes", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert KEYS <= set(rep)
    assert rep["paper_hz"] == 1.99
    assert len(rep["frequencies_hz"]) == 4
    assert np.array(rep["K"]).shape == (4, 4)
    for k in ("m1", "m2", "I1", "I2", "L1", "L2", "L3", "kappa", "eta"):
        assert k in rep["params"]
    for k in ("masses", "inertia_formula", "kappa", "gravity_term", "pose", "thrust"):
        assert k in rep["assumptions"]
    assert {"poles", "natural_frequencies_hz", "damping_ratios"} <= set(rep["damped"])
    assert all(len(z) == 2 for z in rep["damped"]["poles"])


def test_cli_table_and_errors(cli_main, capsys):
    assert cli_main(["modes", "--abdomen", "reduced", "--thrust"]) == 0
    out = capsys.readouterr().out
    assert "paper: 1.99 Hz" in out and "sensitivity" in out and "assumptions" in out
    assert cli_main(["modes", "--theta", "nan"]) == 2
    assert "theta" in capsys.readouterr().err
    assert cli_main(["modes", "--treatment", "xx"]) == 2
    assert "treatment" in capsys.readouterr().err


def test_cli_plot(cli_main, tmp_path, capsys):
    assert cli_main(["modes", "--plot", str(tmp_path)]) == 0
    for name in ("modes.png", "poles.png", "bode.png"):
        path = tmp_path / name
        assert path.exists() and path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_one_notation_for_unstable_modes_in_text_json_and_figures(cli_main, capsys, tmp_path):
    assert modal.format_frequency(-2.2897, "unstable") == "2.290i Hz (unstable)"
    assert cli_main(["modes", "--abdomen", "reduced", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["lowest_nonzero_text"] == "2.290i Hz (unstable)"
    assert rep["frequencies_text"][0] == "2.290i Hz (unstable)"
    assert rep["frequencies_hz"][0] == pytest.approx(-2.29, abs=5e-3)  # numbers stay signed
    assert cli_main(["modes", "--abdomen", "reduced"]) == 0
    text = capsys.readouterr().out
    assert "lowest nonzero undamped frequency 2.290i Hz (unstable)" in text
    assert "-2.290" not in text and "(unstable) Hz" not in text
    from moth.modal.figures import plot_modes

    fig = plot_modes(modal.linear_model(params("fa", "reduced")))
    assert fig.axes[0].get_title() == "mode 0: 2.290i Hz (unstable)"


@pytest.mark.parametrize("value,theta", [("45deg", math.pi / 4), ("45°", math.pi / 4),
                                         ("0.5rad", 0.5), ("-1e1deg", -math.pi / 18)])
def test_cli_angles_take_a_unit(cli_main, capsys, value, theta):
    assert cli_main(["modes", f"--theta={value}", "--json"]) == 0
    rep = json.loads(capsys.readouterr().out)
    assert rep["operating_point"]["theta"] == pytest.approx(theta, rel=1e-12)


@pytest.mark.parametrize("value", ["45", "0.785", "45 degrees", "pi/4"])
def test_cli_bare_angle_refused_with_a_hint(cli_main, capsys, value):
    assert cli_main(["modes", "--phi", value]) == 2
    err = capsys.readouterr().err
    assert "--phi" in err and "add a unit" in err and "45deg" in err


@pytest.mark.parametrize("abdomen", ["regular", "reduced"])
@pytest.mark.parametrize("thrust", [False, True])
@pytest.mark.parametrize("pair", [("tau_abdo", "theta"), ("F", "y"), ("tau_abdo", "beta")])
def test_bode_phase_starts_in_one_interval(abdomen, thrust, pair):
    b = modal.bode(modal.linear_model(params("fa", abdomen), thrust=thrust), *pair)
    assert -math.pi <= b.phase[0] < math.pi
    assert np.all(np.abs(np.diff(b.phase)) <= math.pi)  # unwrapped


def test_pole_map_all_real_keeps_a_y_range_and_merges_coincident_labels():
    from moth.modal.figures import plot_poles

    fig = plot_poles(modal.damped_modes(modal.linear_model(params("fa", "reduced"))))
    ax = fig.axes[0]
    assert ax.get_ylim() == (-1.0, 1.0)
    labels = ax.get_legend_handles_labels()[1]
    assert labels[0] == "1: s = 0 1/s (rigid/neutral) ×4"       # four poles at 0, one label
    assert sum("(unstable)" in x for x in labels) == 1
    numbers = [t.get_text() for t in ax.texts]
    assert numbers == [str(k) for k in range(1, len(labels) + 1)]
