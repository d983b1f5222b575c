"""The authors' modal notebook (``MultibodyModes.nb``) reproduced, and the walk to it.

The paper's 1.99 Hz comes from a Mathematica notebook in the first author's
public repository (:data:`SOURCE`). This module redoes that computation with
the notebook's own parameter cell and its own linearised equations, step by
step as the notebook does it, and walks from this project's recipe
(docs/decisions.md §D10, 2.682 Hz) to the notebook's one deviation at a time.

The notebook, cell by cell (``In[n]`` are its cell labels):

- ``In[9]``, the parameter cell: L1 = 0.908, L2 = 1.9, L3 = 0.75, bhead = 0.5,
  babdo = 0.75 cm; k = 23000 dyn·cm/rad; eta = 14075; rhoa = 0.001; g = 980;
  rhoh = 0.9, rhoabd = 0.4 g/cm³; Cdh = Cda = 1; m1 = 4 rhoh π bhead² L1 / 3,
  **m2 = 4 rhoh π babdo² L2 / 3** (the head-thorax density; rhoabd is never used);
  **I1 = m1 (1 + L1/bhead) L1²/5**, **I2 = 2 m2 L2²/5** (a first I2 with L1² is
  overwritten); Sh = π L1², Sa = π L2²; tho = π/4, pho = 5π/4.
- ``In[30]``: T1 = m1 + m2, T2 = m1 L1, T3 = m2 L2, T4 = ½ rhoa Sh Cdh,
  T5 = ½ rhoa Sa Cda, T6 = m1 L1² + I1, T7 = m1 g L1, T8 = m2 L2² + I2,
  T9 = Tabd + Twng + Ls F sin α (Ls is never defined), T10 = m2 g L2.
- ``In[40]``: the four equations Eq1–Eq4 with every sine and cosine replaced by
  its first-order Taylor form about tho, pho (``Series`` cells ``In[3]``–``In[8]``),
  e.g. sin θ → sin tho + cos tho (θ − tho). Against the equations of motion:
  the y equation has **no gravity term** and the wing force's y component is
  written with a **cosine where the sine belongs**; in the φ equation the
  spring has the **wrong sign** (−k (β − β₀) instead of +k) and the term
  T3 ÿ cos φ has **lost its ÿ** (it reads T3 (cos pho − sin pho (φ − pho))).
- ``In[44]``: ``CoefficientArrays[{Eq1, ..., Eq4}, {ẍ, ÿ, θ̈, φ̈, ẋ, ẏ, θ̇, φ̇, x, y, θ, φ}]``
  in the **absolute** angles θ, φ: the linear coefficient of θ̈ in
  θ̈ (sin tho + cos tho (θ − tho)) is sin tho − tho cos tho, not sin tho, so M
  carries stray tho cos tho, pho cos pho ... terms.
- ``In[46]``: MassMat, DampMat (with ẋ₀ = ẏ₀ = 0, so the quadratic drag drops
  out) and StiffMat are the blocks of the linear coefficients.
- ``In[49]``: Eigenvalues[MassMat] = {30.2554, 5.16869, −4.98745, 0.799058} —
  a "mass matrix" with a negative eigenvalue.
- ``In[50]``: F = 1 dyn, α = π/2 (a placeholder force).
- ``In[51]``–``In[54]``: Eigensystem[{StiffMat, MassMat}, 2] (K v = λ M v, the
  two λ of largest magnitude) = {32169.2, −156.770}; FundFreq =
  √|vals[[2]]| / 2π = **1.99274 Hz**, the square root of the magnitude of a
  *negative* eigenvalue.

Every number here is computed by :func:`recipe` from those formulas; the
notebook's printed outputs (:data:`PRINTED`) are kept only to show the
agreement. The equations are transcribed as plain numpy functions of the
twelve variables (:func:`residuals`); ``CoefficientArrays`` is replaced by
central differences, which are exact here: the residuals are of degree two,
their only second-degree terms are products of an acceleration and an angle,
and at the expansion point one factor of each is zero, so along each variable
they are affine. The same transcription with the correct forms and the project's
parameters gives the generated M, C, K of :func:`moth.modal.analysis.linear_model`, so
the walk (:func:`walk`) starts exactly at the project's recipe.

Units are CGS (cm, g, s, dyn, rad); frequencies in Hz. Why this is read so and
what the walk shows: docs/decisions.md §D10.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.linalg

from moth.io import json_safe
from moth.modal.analysis import PAPER_HZ, PAPER_POSE, format_frequency, modes_of
from moth.model import Params, spheroid_inertia
from moth.model import params as _default_params

__all__ = [
    "FORMS",
    "PRINTED",
    "RECIPES",
    "SOURCE",
    "STEPS",
    "VARIABLES",
    "NotebookMatrices",
    "NotebookParameters",
    "Step",
    "Values",
    "coefficient_arrays",
    "eigen_steps",
    "matrices",
    "notebook_reading",
    "project_reading",
    "project_values",
    "recipe",
    "report",
    "residuals",
    "walk",
]

#: Where the notebook is: repository, commit, path (read for facts only).
SOURCE = {
    "repository": "JorgeBJr/multibodyDynamicsModel",
    "commit": "7891f76f69bebed18aea4b90f686dbc5bcf01bf6",
    "path": "MultibodyModes.nb",
}

#: The recipes ``moth modes --recipe`` knows.
RECIPES = ("project", "notebook-2022")

#: The twelve variables of ``CoefficientArrays`` (``In[44]``), in its order.
VARIABLES = ("xdd", "ydd", "thdd", "phdd", "xd", "yd", "thd", "phd", "x", "y", "th", "ph")

#: The notebook's printed outputs, for comparison only (never used in a computation).
PRINTED = {
    "eigenvalues_M": (30.255371286165907, 5.168692399392389, -4.987445407039187,
                      0.799058432617363),                                   # Out[49]
    "eigenvalues_K": ((2385.8940412951033, 11223.56725884764),
                      (2385.8940412951033, -11223.56725884764), (0.0, 0.0), (0.0, 0.0)),  # Out[51]
    "lambda_pair": (32169.237483790286, -156.76975679910453),               # Out[52]
    "eigenvectors": ((0.0857396796654484, 0.36775973574296006, -0.9253599946122099,
                      0.033322131810935844),
                     (-0.5144099183973614, -0.8286192175271868, -0.15482228733438494,
                      -0.15748869020854114)),                               # Out[52]
    "fund_freq_hz": 1.9927429160711314,                                    # Out[54]
}

#: The equation forms that can deviate from the equations of motion (``In[40]``, ``In[44]``).
FORMS = {
    "y-no-gravity": "In[40] Eq2: the y equation has no gravity term (m1 + m2) g",
    "y-force-cos": "In[40] Eq2: the wing force's y component uses cos(alpha + theta) where "
                   "sin(alpha + theta) belongs",
    "phi-spring-sign": "In[40] Eq4: the spring enters the phi equation as -k (beta - beta0) "
                       "instead of +k (beta - beta0)",
    "phi-no-ydd": "In[40] Eq4: the term m2 L2 ydd cos(phi) has lost its ydd: "
                  "T3 (cos pho - sin pho (phi - pho))",
    "taylor-absolute": "In[44]: CoefficientArrays in the absolute angles theta, phi (expanded "
                       "about theta = phi = 0), not in deviations from tho, pho",
}


# -- parameters ----------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class NotebookParameters:
    """The notebook's parameter cell (``In[9]``), CGS units, and its derived values.

    Attributes
    ----------
    L1, L2, L3 : float
        Joint to the head-thorax centre, to the abdomen centre, to the force point [cm]
        (L1 and L2 double as the long semi-axes in m1, m2, I1, I2).
    bhead, babdo : float
        Short semi-axes [cm].
    k : float
        Spring [dyn·cm/rad].
    eta : float
        Damper [dyn·cm·s/rad].
    rhoa : float
        Air density [g/cm³].
    g : float
        Gravity [cm/s²].
    rhoh, rhoabd : float
        Densities [g/cm³]; the cell defines rhoabd but m2 uses rhoh.
    Cdh, Cda : float
        Drag coefficients (dimensionless).
    tho, pho : float
        The pose [rad].
    F, alpha : float
        ``Falpha`` (``In[50]``): F [dyn] and α [rad] substituted into StiffMat.
    """

    L1: float = 0.908
    L2: float = 1.9
    L3: float = 0.75
    bhead: float = 0.5
    babdo: float = 0.75
    k: float = 23000.0
    eta: float = 14075.0
    rhoa: float = 0.001
    g: float = 980.0
    rhoh: float = 0.9
    rhoabd: float = 0.4
    Cdh: float = 1.0
    Cda: float = 1.0
    tho: float = math.pi / 4
    pho: float = 5 * math.pi / 4
    F: float = 1.0
    alpha: float = math.pi / 2

    @property
    def m1(self) -> float:
        """4 rhoh π bhead² L1 / 3 [g]."""
        return 4 * self.rhoh * math.pi * self.bhead**2 * self.L1 / 3

    @property
    def m2(self) -> float:
        """4 rhoh π babdo² L2 / 3 [g] (the head-thorax density, as the cell has it)."""
        return 4 * self.rhoh * math.pi * self.babdo**2 * self.L2 / 3

    @property
    def I1(self) -> float:
        """m1 (1 + L1/bhead) L1² / 5 [g·cm²]."""
        return self.m1 * (1 + self.L1 / self.bhead) * self.L1**2 / 5

    @property
    def I2(self) -> float:
        """2 m2 L2² / 5 [g·cm²] (the cell's second, final assignment)."""
        return 2 * self.m2 * self.L2**2 / 5

    @property
    def Sh(self) -> float:
        """π L1² [cm²]."""
        return math.pi * self.L1**2

    @property
    def Sa(self) -> float:
        """π L2² [cm²]."""
        return math.pi * self.L2**2

    def as_dict(self) -> dict:
        """The cell's values and the derived m1, m2, I1, I2, Sh, Sa."""
        d = dataclasses.asdict(self)
        d.update({n: getattr(self, n) for n in ("m1", "m2", "I1", "I2", "Sh", "Sa")})
        return d


@dataclasses.dataclass(frozen=True)
class Values:
    """The numbers the linearised equations take (CGS).

    Attributes
    ----------
    m1, m2 : float  [g]
    I1, I2 : float  [g·cm²] about the centres
    L1, L2 : float  [cm]
    k : float  [dyn·cm/rad]
    eta : float  [dyn·cm·s/rad]
    g : float  [cm/s²]
    F, alpha : float  [dyn], [rad] the wing force at the operating point
    theta0, phi0 : float  [rad] the pose
    T4, T5 : float  [g/cm] ½ ρ_air S C_d of each body; they multiply ẋ₀ = ẏ₀ = 0
    """

    m1: float
    m2: float
    I1: float
    I2: float
    L1: float
    L2: float
    k: float
    eta: float
    g: float
    F: float
    alpha: float
    theta0: float
    phi0: float
    T4: float = 0.0
    T5: float = 0.0

    @classmethod
    def of_notebook(cls, nb: NotebookParameters) -> Values:
        """The values of the notebook's cells ``In[9]``, ``In[30]`` and ``In[50]``."""
        return cls(m1=nb.m1, m2=nb.m2, I1=nb.I1, I2=nb.I2, L1=nb.L1, L2=nb.L2, k=nb.k,
                   eta=nb.eta, g=nb.g, F=nb.F, alpha=nb.alpha, theta0=nb.tho, phi0=nb.pho,
                   T4=0.5 * nb.rhoa * nb.Sh * nb.Cdh, T5=0.5 * nb.rhoa * nb.Sa * nb.Cda)


def project_values(p: Params | None = None, theta0: float = PAPER_POSE[0],
                   phi0: float = PAPER_POSE[1]) -> Values:
    """The project recipe's values (docs/decisions.md §D10): Table A2, spheroid inertia, u = 0.

    The project's drag has zero slope at rest (§D3), so T4 = T5 = 0.
    """
    p = _default_params() if p is None else p
    if not isinstance(p, Params):
        raise ValueError(f"params: expected a moth.model.Params, got {type(p).__name__}")
    return Values(m1=p.m1, m2=p.m2, I1=p.I1, I2=p.I2, L1=p.L1, L2=p.L2, k=p.kappa, eta=p.eta,
                  g=p.g, F=0.0, alpha=0.0, theta0=theta0, phi0=phi0)


# -- the equations (In[40]) ----------------------------------------------------------
def residuals(z, v: Values, forms=frozenset()) -> np.ndarray:
    """The notebook's Eq1–Eq4 as lhs − rhs, with the chosen deviating forms.

    Every sine and cosine is the first-order Taylor form about (theta0, phi0)
    of the notebook's ``Series`` cells. Without any of :data:`FORMS` the four
    residuals are the linearised equations of motion of the project's model
    (docs/decisions.md §D4) at zero velocity; each form named in ``forms``
    replaces one term by the notebook's.

    Parameters
    ----------
    z : array, shape (12,)
        The variables in the order of :data:`VARIABLES` [cm/s², rad/s², cm/s, rad/s, cm, rad].
    v : Values
    forms : set of str
        Names from :data:`FORMS`; ``"taylor-absolute"`` is not a form of the
        residuals but of where they are expanded (:func:`coefficient_arrays`) and
        is ignored here.

    Returns
    -------
    ndarray, shape (4,)
        [dyn, dyn, dyn·cm, dyn·cm]; a polynomial of degree two in ``z``.
    """
    xdd, ydd, thdd, phdd, xd, yd, thd, phd, _x, _y, th, ph = (float(c) for c in z)
    t0, p0, a = v.theta0, v.phi0, v.alpha
    s, c = math.sin, math.cos
    T1, T2, T3 = v.m1 + v.m2, v.m1 * v.L1, v.m2 * v.L2
    T6, T7 = v.m1 * v.L1**2 + v.I1, v.m1 * v.g * v.L1
    T8, T10 = v.m2 * v.L2**2 + v.I2, v.m2 * v.g * v.L2
    sin_th = s(t0) + c(t0) * (th - t0)            # LinSth (In[3])
    cos_th = c(t0) - s(t0) * (th - t0)            # LinCth (In[5])
    sin_ph = s(p0) + c(p0) * (ph - p0)
    cos_ph = c(p0) - s(p0) * (ph - p0)
    cos_tha = c(a + t0) - s(a + t0) * (th - t0)   # LinCtha (In[6])
    sin_tha = s(a + t0) + c(a + t0) * (th - t0)   # LinStha (In[7])
    dbeta = (ph - th - math.pi) - (p0 - t0 - math.pi)
    xdo = ydo = 0.0  # DampMat /. {xdo -> 0, ydo -> 0} (In[46])
    drag_x = (v.T4 + v.T5) * (xdo**2 + 2 * xdo * (xd - xdo))  # Linx2 (In[8])
    drag_y = (v.T4 + v.T5) * (ydo**2 + 2 * ydo * (yd - ydo))
    wing_y = cos_tha if "y-force-cos" in forms else sin_tha
    gravity_y = 0.0 if "y-no-gravity" in forms else T1 * v.g
    spring_phi = -v.k if "phi-spring-sign" in forms else v.k
    ydd_phi = 1.0 if "phi-no-ydd" in forms else ydd
    eq1 = T1 * xdd - T2 * thdd * sin_th - T3 * phdd * sin_ph - (v.F * cos_tha - drag_x)
    eq2 = (T1 * ydd + T2 * thdd * cos_th + T3 * phdd * cos_ph + gravity_y
           - (v.F * wing_y - drag_y))
    # T9 = Tabd + Twng + Ls F sin(alpha) holds no variable: a constant, zero here
    eq3 = (T6 * thdd - T2 * xdd * sin_th + T2 * ydd * cos_th - v.k * dbeta + T7 * cos_th
           - v.eta * (phd - thd))
    eq4 = (T8 * phdd - T3 * xdd * sin_ph + T3 * ydd_phi * cos_ph + spring_phi * dbeta
           + T10 * cos_ph + v.eta * (phd - thd))
    return np.array([eq1, eq2, eq3, eq4])


def _check_forms(forms) -> frozenset:
    forms = frozenset(forms)
    unknown = sorted(forms - set(FORMS))
    if unknown:
        raise ValueError(f"forms: unknown {', '.join(unknown)}; expected some of "
                         f"{', '.join(FORMS)}")
    return forms


#: Step of the central differences. The residuals' only second-degree terms are products of an
#: acceleration and an angle, one of which is zero at the expansion point, so along each
#: variable they are affine and the difference is exact for any step; a large power of two
#: keeps the rounding of the constant terms (k pi ~ 7e4 dyn cm) below 1e-15 relative.
_STEP = 2.0**20


def coefficient_arrays(v: Values, forms=frozenset()):
    """``CoefficientArrays`` of the residuals up to first order (``In[44]``).

    With ``"taylor-absolute"`` in ``forms`` the residuals are expanded about the
    origin of the twelve variables (θ = φ = 0), as the notebook's call does;
    otherwise about the pose (θ = theta0, φ = phi0), i.e. in deviations.

    Returns
    -------
    A0 : ndarray, shape (4,)
        The residuals at the expansion point.
    A1 : ndarray, shape (4, 12)
        Their linear coefficients, columns in the order of :data:`VARIABLES`: central
        differences, exact because the residuals are affine along each variable at the
        expansion point (``_STEP``).
    """
    forms = _check_forms(forms)
    z0 = np.zeros(12)
    if "taylor-absolute" not in forms:
        z0[10], z0[11] = v.theta0, v.phi0
    A1 = np.empty((4, 12))
    for j in range(12):
        e = np.zeros(12)
        e[j] = _STEP
        A1[:, j] = (residuals(z0 + e, v, forms) - residuals(z0 - e, v, forms)) / (2.0 * _STEP)
    return residuals(z0, v, forms), A1


@dataclasses.dataclass(frozen=True)
class NotebookMatrices:
    """MassMat, DampMat and StiffMat (``In[46]``): M q̈ + C q̇ + K q + A0 = 0.

    Attributes
    ----------
    M, C, K : ndarray, shape (4, 4)
        Rows: the x, y, θ, φ equations; columns: x, y, θ, φ (their second
        derivatives, first derivatives and values). May be non-symmetric.
    A0 : ndarray, shape (4,)
        The constant terms.
    values : Values
    forms : frozenset of str
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    A0: np.ndarray
    values: Values
    forms: frozenset


def matrices(v: Values, forms=frozenset()) -> NotebookMatrices:
    """M, C, K of the residuals (``In[44]``, ``In[46]``)."""
    forms = _check_forms(forms)
    A0, A1 = coefficient_arrays(v, forms)
    return NotebookMatrices(M=A1[:, 0:4], C=A1[:, 4:8], K=A1[:, 8:12], A0=A0, values=v,
                            forms=forms)


# -- the eigen steps (In[49]-In[54]) -------------------------------------------------------
def _mathematica_order(w) -> np.ndarray:
    """Eigenvalues as Mathematica lists them: by decreasing magnitude (then imaginary part)."""
    w = np.asarray(w, dtype=complex)
    return w[np.lexsort((-w.imag, -np.abs(w)))]


def _real_if_close(w, tol: float = 1e-9):
    w = np.asarray(w, dtype=complex)
    scale = max(float(np.max(np.abs(w))), np.finfo(float).tiny)
    if np.all(np.abs(w.imag) <= tol * scale):
        return [float(x) for x in w.real]
    return [[float(x.real), float(x.imag)] for x in w]


def eigen_steps(M, K) -> dict:
    """The notebook's eigen cells on (M, K).

    Returns
    -------
    dict
        ``eigenvalues_M`` (``In[49]``, Mathematica's order, real numbers or [re, im]),
        ``eigenvalues_K`` (``In[51]``, [re, im]), ``lambdas`` (all four λ of
        K v = λ M v, [re, im], Mathematica's order), ``lambda_pair`` (``In[52]``:
        the two of largest magnitude), ``eigenvectors`` (their unit vectors, rows;
        sign: largest component positive), ``vals2`` (``In[53]``: the second of the
        pair) and ``fund_freq_hz`` (``In[54]``: √|vals2| / 2π [Hz]).
    """
    M = np.asarray(M, dtype=np.float64)
    K = np.asarray(K, dtype=np.float64)
    w, V = scipy.linalg.eig(K, M)
    order = np.lexsort((-w.imag, -np.abs(w)))
    w, V = w[order], V[:, order]
    pair = w[:2]
    vecs = []
    for j in range(2):
        v = V[:, j] / np.linalg.norm(V[:, j])
        k = int(np.argmax(np.abs(v)))
        v = v * (np.abs(v[k]) / v[k])  # largest component real and positive
        vecs.append([float(x) for x in v.real] if np.allclose(v.imag, 0.0)
                    else [[float(x.real), float(x.imag)] for x in v])
    vals2 = complex(pair[1])
    return {
        "eigenvalues_M": _real_if_close(_mathematica_order(np.linalg.eigvals(M))),
        "eigenvalues_K": [[float(x.real), float(x.imag)]
                          for x in _mathematica_order(np.linalg.eigvals(K))],
        "lambdas": [[float(x.real), float(x.imag)] for x in w],
        "lambda_pair": _real_if_close(pair),
        "eigenvectors": vecs,
        "vals2": vals2.real if abs(vals2.imag) <= 1e-9 * abs(vals2) else [vals2.real, vals2.imag],
        "fund_freq_hz": math.sqrt(abs(vals2)) / (2 * math.pi),
    }


def notebook_reading(M, K) -> float:
    """The notebook's frequency: √|λ| / 2π of the second-largest |λ| of K v = λ M v [Hz]."""
    return float(eigen_steps(M, K)["fund_freq_hz"])


def project_reading(M, K) -> tuple:
    """The project's frequency: the lowest non-rigid mode, signed (negative: ω² < 0) [Hz].

    Returns
    -------
    (float, str)
        The signed frequency of :attr:`moth.modal.analysis.UndampedModes.lowest_nonzero_hz`
        and the mode's kind ("oscillatory", "unstable", "complex").
    """
    modes = modes_of(M, K)
    i = modes.lowest_nonzero
    return float(modes.frequencies_hz[i]), modes.kinds[i]


# -- the recipe -----------------------------------------------------------------------
def recipe(nb: NotebookParameters | None = None) -> dict:
    """The notebook's computation, step by step, from its own cells.

    Parameters
    ----------
    nb : NotebookParameters, optional
        Default: the cell as the notebook has it.

    Returns
    -------
    dict
        JSON-ready: ``source``, ``parameters`` (the cell and m1, m2, I1, I2, Sh, Sa),
        ``terms`` (T1–T8, T10 of ``In[30]``), ``forms`` (all of :data:`FORMS`),
        ``M``, ``C``, ``K`` (4×4), ``A0``, the keys of :func:`eigen_steps`,
        ``printed`` (:data:`PRINTED`) and ``agreement`` (the largest relative
        difference from the printed numbers, per output).
    """
    nb = NotebookParameters() if nb is None else nb
    v = Values.of_notebook(nb)
    mats = matrices(v, FORMS)
    eig = eigen_steps(mats.M, mats.K)
    terms = {"T1": v.m1 + v.m2, "T2": v.m1 * v.L1, "T3": v.m2 * v.L2, "T4": v.T4, "T5": v.T5,
             "T6": v.m1 * v.L1**2 + v.I1, "T7": v.m1 * v.g * v.L1,
             "T8": v.m2 * v.L2**2 + v.I2, "T10": v.m2 * v.g * v.L2}

    def rel(a, b):
        a, b = np.abs(np.asarray(a, float)), np.abs(np.asarray(b, float))
        return float(np.max(np.abs(a - b) / np.maximum(np.abs(b), 1e-300)))

    printed_vecs = np.array(PRINTED["eigenvectors"])
    ours_vecs = np.real(np.array(eig["eigenvectors"]))
    agreement = {
        "eigenvalues_M": rel(eig["eigenvalues_M"], PRINTED["eigenvalues_M"]),
        "lambda_pair": rel(eig["lambda_pair"], PRINTED["lambda_pair"]),
        "eigenvectors_up_to_sign": float(np.max(np.abs(np.abs(np.sum(
            printed_vecs * ours_vecs, axis=1)) - 1.0))),
        "fund_freq_hz": rel(eig["fund_freq_hz"], PRINTED["fund_freq_hz"]),
    }
    return json_safe({
        "recipe": "notebook-2022", "source": dict(SOURCE), "parameters": nb.as_dict(),
        "terms": terms, "forms": dict(FORMS), "variables": list(VARIABLES),
        "M": mats.M, "C": mats.C, "K": mats.K, "A0": mats.A0, **eig,
        "paper_hz": PAPER_HZ, "printed": PRINTED, "agreement": agreement,
    })


# -- the walk ---------------------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class Step:
    """One deviation of the notebook from the project's recipe.

    Attributes
    ----------
    name : str
    title : str
        What changes, in words.
    cell : str
        The notebook cell it is in.
    form : str or None
        The name in :data:`FORMS` it switches on, if it is an equation form.
    """

    name: str
    title: str
    cell: str
    form: str | None = None


#: The walk's steps in the notebook's order (parameter cell, equations, CoefficientArrays, Falpha,
#: the reading).
STEPS = (
    Step("m2-density", "abdomen mass with the head-thorax density 0.9 (not 0.4): "
         "m2 = 4 rhoh pi babdo^2 L2 / 3", "In[9]"),
    Step("I1-formula", "I1 = m1 (1 + L1/bhead) L1^2 / 5 (not m1 (a1^2 + b1^2) / 5)", "In[9]"),
    Step("I2-formula", "I2 = 2 m2 L2^2 / 5 (not m2 (a2^2 + b2^2) / 5)", "In[9]"),
    Step("damping-constants", "eta = 14075, rhoa = 0.001, Cd = 1, S = pi L^2 (C only; the drag "
         "is multiplied by xdot0 = ydot0 = 0)", "In[9], In[30]"),
    Step("y-no-gravity", FORMS["y-no-gravity"], "In[40]", "y-no-gravity"),
    Step("y-force-cos", FORMS["y-force-cos"], "In[40]", "y-force-cos"),
    Step("phi-spring-sign", FORMS["phi-spring-sign"], "In[40]", "phi-spring-sign"),
    Step("phi-no-ydd", FORMS["phi-no-ydd"], "In[40]", "phi-no-ydd"),
    Step("taylor-absolute", FORMS["taylor-absolute"], "In[44]", "taylor-absolute"),
    Step("F-alpha", "a placeholder wing force F = 1 dyn at alpha = pi/2 in K", "In[50]"),
    Step("reading", "the frequency read as sqrt|lambda| / 2 pi of vals[[2]], the negative "
         "eigenvalue, instead of the lowest mode with its sign", "In[52]-In[54]"),
)


def _values(names, p: Params, nb: NotebookParameters, theta0: float, phi0: float) -> Values:
    """The values after the parameter steps in ``names`` (the others stay the project's)."""
    v = project_values(p, theta0, phi0)
    nbv = Values.of_notebook(nb)
    m2 = nbv.m2 if "m2-density" in names else v.m2
    I1 = nbv.I1 if "I1-formula" in names else v.I1
    I2 = (2 * m2 * v.L2**2 / 5 if "I2-formula" in names
          else spheroid_inertia(m2, p.a2, p.b2, p.inertia_formula))
    changes = {"m2": m2, "I1": I1, "I2": I2}
    if "damping-constants" in names:
        changes.update(eta=nbv.eta, T4=nbv.T4, T5=nbv.T5)
    if "F-alpha" in names:
        changes.update(F=nbv.F, alpha=nbv.alpha)
    return dataclasses.replace(v, **changes)


def _row(names, p, nb, theta0, phi0) -> dict:
    v = _values(names, p, nb, theta0, phi0)
    forms = frozenset(s.form for s in STEPS if s.name in names and s.form)
    mats = matrices(v, forms)
    eig = eigen_steps(mats.M, mats.K)
    hz, kind = project_reading(mats.M, mats.K)
    if "reading" in names:
        hz, kind = eig["fund_freq_hz"], "oscillatory"
    nonzero = [lam for lam in eig["lambdas"] if math.hypot(*lam) > 1e-9 * max(
        math.hypot(*x) for x in eig["lambdas"])]
    m_eig = np.linalg.eigvals(mats.M)
    return {"frequency_hz": float(hz), "kind": kind, "text": format_frequency(hz, kind),
            "lambdas_nonzero": nonzero, "min_eig_M": float(np.min(m_eig.real)),
            "M": mats.M, "C": mats.C, "K": mats.K,
            "notebook_reading_hz": eig["fund_freq_hz"]}


def walk(p: Params | None = None, nb: NotebookParameters | None = None) -> list[dict]:
    """From the project's recipe to the notebook's, one deviation (:data:`STEPS`) at a time.

    Row 0 is the project's recipe (docs/decisions.md §D10) computed by the same
    transcription with the correct forms (its M, C, K equal
    :func:`moth.modal.analysis.linear_model`'s); row k adds step k to the steps before it,
    so the last row is the notebook's recipe. Until the ``reading`` step the
    frequency is the project's reading (:func:`project_reading`: the lowest
    non-rigid mode, negative for ω² < 0); from it on, the notebook's
    (:func:`notebook_reading`).

    Parameters
    ----------
    p : Params, optional
        The project's parameters; default ``moth.model.params()`` (fa, regular).
    nb : NotebookParameters, optional
        Default: the notebook's cell.

    Returns
    -------
    list of dict
        ``step`` (0 for the project's recipe), ``name``, ``title``, ``cell``,
        ``frequency_hz`` (signed), ``kind``, ``text`` ("1.993i Hz (unstable)"),
        ``alone_hz``, ``alone_kind``, ``alone_text`` (this deviation alone on the
        project's recipe), ``lambdas_nonzero`` (λ of K v = λ M v, [re, im]),
        ``min_eig_M`` (the smallest real part of M's eigenvalues; negative: not a
        mass matrix), ``notebook_reading_hz``, ``M``, ``C``, ``K``.
    """
    p = _default_params() if p is None else p
    nb = NotebookParameters() if nb is None else nb
    theta0, phi0 = nb.tho, nb.pho
    rows = []
    first = _row(set(), p, nb, theta0, phi0)
    rows.append({"step": 0, "name": "project", "cell": "-",
                 "title": "this project's recipe: Table A2, spheroid inertia, the equations of "
                          "motion linearised in deviations, u = 0, the lowest mode with its sign",
                 **first, "alone_hz": first["frequency_hz"], "alone_kind": first["kind"],
                 "alone_text": first["text"]})
    done: set = set()
    for k, step in enumerate(STEPS, start=1):
        done.add(step.name)
        row = _row(done, p, nb, theta0, phi0)
        alone = _row({step.name}, p, nb, theta0, phi0)
        rows.append({"step": k, "name": step.name, "cell": step.cell, "title": step.title, **row,
                     "alone_hz": alone["frequency_hz"], "alone_kind": alone["kind"],
                     "alone_text": alone["text"]})
    return json_safe(rows)


def report() -> dict:
    """The notebook's recipe (:func:`recipe`) with the walk (:func:`walk`) under ``"walk"``."""
    rep = recipe()
    rep["walk"] = walk()
    return rep
