"""The authors' modal notebook reproduced (issue 17, part 4) and the walk to it from the project's recipe."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from moth import cli
from moth.modal import analysis as modal
from moth.modal import notebook
from moth.model import params

# What MultibodyModes.nb printed (JorgeBJr/multibodyDynamicsModel@7891f76): Out[49], Out[52], Out[54].
NOTEBOOK_EIG_M = [30.2554, 5.16869, -4.98745, 0.799058]
NOTEBOOK_LAMBDAS = [32169.2375, -156.769757]


@pytest.fixture(scope="module")
def rep():
    return notebook.report()


def test_recipe_gives_the_notebooks_numbers(rep):
    assert round(rep["fund_freq_hz"], 4) == 1.9927
    assert rep["fund_freq_hz"] == pytest.approx(1.9927429160711314, rel=1e-9)
    # the eigenvalues of its M to 4 significant digits (and far better), in Mathematica's order
    assert [float(f"{v:.4g}") for v in rep["eigenvalues_M"]] == [float(f"{v:.4g}")
                                                                  for v in NOTEBOOK_EIG_M]
    np.testing.assert_allclose(rep["eigenvalues_M"], NOTEBOOK_EIG_M, rtol=1e-5)
    np.testing.assert_allclose(rep["lambda_pair"], NOTEBOOK_LAMBDAS, rtol=1e-8)
    assert rep["vals2"] == pytest.approx(-156.769757, rel=1e-8)
    # Out[51]: StiffMat /. Falpha has the eigenvalues 2385.89 ± 11223.57 i, 0, 0
    np.testing.assert_allclose(rep["eigenvalues_K"][:2], [[2385.894041, 11223.567259],
                                                          [2385.894041, -11223.567259]], rtol=1e-8)
    assert np.allclose(rep["eigenvalues_K"][2:], 0.0)
    for key, worst in rep["agreement"].items():
        assert worst < 1e-9, key


def test_the_cells_numbers_by_hand():
    """m2 with rhoh, I1 = m1 (1 + L1/b) L1^2/5, I2 = 2 m2 L2^2/5 (In[9])."""
    nb = notebook.NotebookParameters()
    assert nb.m1 == pytest.approx(0.9 * 4 / 3 * math.pi * 0.5**2 * 0.908)
    assert nb.m2 == pytest.approx(0.9 * 4 / 3 * math.pi * 0.75**2 * 1.9)  # 0.9, not 0.4
    assert nb.I1 == pytest.approx(nb.m1 * (1 + 0.908 / 0.5) * 0.908**2 / 5)
    assert nb.I2 == pytest.approx(2 * nb.m2 * 1.9**2 / 5)


def test_matrices_are_the_notebooks_closed_forms():
    """M, K entry by entry from the notebook's Eq1-Eq4 with absolute-angle Taylor forms."""
    nb = notebook.NotebookParameters()
    v = notebook.Values.of_notebook(nb)
    m = notebook.matrices(v, notebook.FORMS)
    t0, p0, s, c = nb.tho, nb.pho, math.sin, math.cos
    T1, T2, T3 = nb.m1 + nb.m2, nb.m1 * nb.L1, nb.m2 * nb.L2
    T6, T8 = nb.m1 * nb.L1**2 + nb.I1, nb.m2 * nb.L2**2 + nb.I2
    T7, T10 = nb.m1 * nb.g * nb.L1, nb.m2 * nb.g * nb.L2
    M = [[T1, 0, -T2 * (s(t0) - t0 * c(t0)), -T3 * (s(p0) - p0 * c(p0))],
         [0, T1, T2 * (c(t0) + t0 * s(t0)), T3 * (c(p0) + p0 * s(p0))],
         [-T2 * (s(t0) - t0 * c(t0)), T2 * (c(t0) + t0 * s(t0)), T6, 0],
         [-T3 * (s(p0) - p0 * c(p0)), 0, 0, T8]]  # row 4: the y-double-dot term is missing
    fs = nb.F * s(nb.alpha + t0)
    K = [[0, 0, fs, 0], [0, 0, fs, 0], [0, 0, nb.k - T7 * s(t0), -nb.k],
         [0, 0, nb.k, -nb.k - (T3 + T10) * s(p0)]]  # the spring's sign flipped in row 4
    C = [[0] * 4, [0] * 4, [0, 0, nb.eta, -nb.eta], [0, 0, -nb.eta, nb.eta]]
    np.testing.assert_allclose(m.M, M, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(m.K, K, rtol=1e-14, atol=1e-12)
    np.testing.assert_allclose(m.C, C, rtol=1e-14, atol=1e-12)


def test_residuals_are_affine_along_each_variable_at_the_expansion_point():
    """Why central differences give CoefficientArrays' linear coefficients exactly."""
    rng = np.random.default_rng(3)
    v = notebook.Values.of_notebook(notebook.NotebookParameters())
    for forms in (frozenset(), frozenset(notebook.FORMS) - {"taylor-absolute"},
                  frozenset(notebook.FORMS)):
        z0 = np.zeros(12)
        if "taylor-absolute" not in forms:
            z0[10], z0[11] = v.theta0, v.phi0
        _, A1 = notebook.coefficient_arrays(v, forms)
        f0 = notebook.residuals(z0, v, forms)
        for j in range(12):
            h = rng.uniform(0.1, 3.0)
            e = np.zeros(12)
            e[j] = h
            np.testing.assert_allclose(notebook.residuals(z0 + e, v, forms), f0 + A1[:, j] * h,
                                       rtol=1e-13, atol=1e-10)
        # and of degree two overall: the third difference along a random direction vanishes
        d = rng.normal(size=12)
        f = [notebook.residuals(z0 + k * d, v, forms) for k in (-1, 0, 1, 2)]
        np.testing.assert_allclose(f[3] - 3 * f[2] + 3 * f[1] - f[0], 0.0, atol=1e-8)


def test_default_recipe_still_gives_2_682_hz():
    modes = modal.undamped_modes(modal.linear_model(params()))
    assert round(modes.lowest_nonzero_hz, 3) == 2.682


def test_walk_starts_at_the_project_recipe_and_ends_at_the_notebook(rep):
    rows = rep["walk"]
    assert [r["name"] for r in rows] == ["project"] + [s.name for s in notebook.STEPS]
    assert [r["step"] for r in rows] == list(range(len(rows)))
    lm = modal.linear_model(params())
    first = rows[0]
    for name in ("M", "C", "K"):
        ours = np.asarray(first[name])
        ref = getattr(lm, name)
        np.testing.assert_allclose(ours, ref, rtol=1e-13, atol=1e-13 * np.abs(ref).max())
    assert first["frequency_hz"] == pytest.approx(modal.undamped_modes(lm).lowest_nonzero_hz,
                                                  rel=1e-12)
    assert round(first["frequency_hz"], 3) == 2.682
    last = rows[-1]
    for name in ("M", "C", "K"):
        np.testing.assert_allclose(last[name], rep[name], rtol=1e-12, atol=1e-9)
    assert last["frequency_hz"] == pytest.approx(rep["fund_freq_hz"], rel=1e-12)
    assert last["text"] == "1.993 Hz"


def test_every_walk_step_has_a_finite_frequency(rep):
    for row in rep["walk"]:
        assert math.isfinite(row["frequency_hz"]) and math.isfinite(row["alone_hz"]), row["name"]
        assert math.isfinite(row["min_eig_M"]) and math.isfinite(row["notebook_reading_hz"])


def test_walk_shows_where_the_sign_turns(rep):
    """The absolute-angle CoefficientArrays make M indefinite and the mode unstable; the
    notebook's reading turns the imaginary frequency into a real one."""
    by = {r["name"]: r for r in rep["walk"]}
    assert by["phi-no-ydd"]["min_eig_M"] > 0 and by["phi-no-ydd"]["kind"] == "oscillatory"
    assert by["taylor-absolute"]["min_eig_M"] < 0 and by["taylor-absolute"]["kind"] == "unstable"
    assert by["F-alpha"]["frequency_hz"] == pytest.approx(-rep["fund_freq_hz"], rel=1e-9)
    assert by["reading"]["kind"] == "oscillatory"
    # steps that only touch constants or C leave the frequency where it was
    names = [r["name"] for r in rep["walk"]]
    for quiet in ("damping-constants", "y-no-gravity", "y-force-cos"):
        i = names.index(quiet)
        assert rep["walk"][i]["frequency_hz"] == pytest.approx(rep["walk"][i - 1]["frequency_hz"],
                                                               rel=1e-12)


def test_notebook_lengths_spring_and_gravity_are_table_a2():
    """The walk has no hidden step: the cell's other numbers are the project's."""
    nb, p = notebook.NotebookParameters(), params()
    assert (nb.L1, nb.L2, nb.bhead, nb.babdo, nb.k, nb.g) == (p.L1, p.L2, p.b1, p.b2, p.kappa, p.g)
    assert p.a1 == p.L1 and p.a2 == p.L2 and nb.rhoh == p.rho1
    assert (nb.tho, nb.pho) == modal.PAPER_POSE


def test_unknown_form_is_refused():
    v = notebook.project_values()
    with pytest.raises(ValueError, match="forms: unknown sideways"):
        notebook.matrices(v, {"sideways"})


def test_cli_notebook_recipe(capsys):
    assert cli.main(["modes", "--recipe", "notebook-2022", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["recipe"] == "notebook-2022"
    assert round(out["fund_freq_hz"], 4) == 1.9927
    np.testing.assert_allclose(out["eigenvalues_M"], NOTEBOOK_EIG_M, rtol=1e-5)
    np.testing.assert_allclose(out["lambda_pair"], NOTEBOOK_LAMBDAS, rtol=1e-8)
    assert len(out["walk"]) == len(notebook.STEPS) + 1
    assert cli.main(["modes", "--recipe", "notebook-2022"]) == 0
    text = capsys.readouterr().out
    assert "FundFreq = sqrt(|vals[[2]]|)/(2 pi) = 1.99274 Hz" in text
    assert "{30.2554, 5.16869, -4.98745, 0.799058}" in text
    assert "1.993i Hz (unstable)" in text and "taylor-absolute" in text


def test_cli_default_recipe_is_unchanged(capsys):
    assert cli.main(["modes", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["recipe"] == "project"
    assert round(out["lowest_nonzero_hz"], 3) == 2.682
