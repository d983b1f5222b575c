"""Modal analysis of the two-body moth (paper appendix, "Estimating the fundamental frequency").

The recipe of eqs. A.34–A.37, as written:

1. Operating point (A.34): x = y = 0, θ = π/4, φ = 5π/4 (abdomen aligned with
   the head-thorax), all velocities zero. Controls zero unless ``thrust=True``.
2. Linearise M(q) q̈ = f(q, q̇, u) there (A.35): M δq̈ + C δq̇ + K δq = B δu with
   M = M(q₀), C = −∂f/∂q̇, K = −∂f/∂q, B = ∂f/∂u, all from the generated code
   :func:`moth.dynamics.linearization`.
3. Undamped eigenproblem (A.36–A.37): K v = ω² M v, i.e. eig(M⁻¹K); the modal
   frequencies are f = ω / 2π [Hz]. The paper reports 1.99 Hz as the lowest.

Why the recipe is read this way, and what it gives: docs/decisions.md §D10.

How K treats gravity (the decision this module makes visible)
-------------------------------------------------------------
K = −∂f/∂q keeps the angle dependence of the gravity efforts: with
V_g = m1 g (y + L1 sin θ) + m2 g (y + L2 sin φ),
K_θθ = κ − m1 g L1 sin θ₀ and K_φφ = κ − m2 g L2 sin φ₀. At the paper's pose
the head-thorax points up (θ₀ = π/4: inverted pendulum, −m1 g L1/√2) and the
abdomen hangs (φ₀ = 5π/4: +m2 g L2/√2). The pose is *not* an equilibrium:
without thrust the moth falls freely, q̈₀ = M⁻¹f = (0, −g, 0, 0). The generated
K leaves out the term ∂(M(q) q̈₀)/∂q δq that a linearisation about the falling
trajectory would contain; in free fall that term cancels the gravity stiffness
exactly (equivalence principle), leaving only the spring. The default here is
the recipe as written (``k_convention="partial"``, generated K);
``k_convention="consistent"`` adds the term, and :func:`sensitivity` shows both.

``thrust=True`` adds a hover thrust fixed to the body: F = (m1 + m2) g at
α = π/2 − θ₀, so the force is vertical at the pose and cancels the weight. It
rotates with the head-thorax (its direction is θ + α), so it adds
K_xθ = F sin(θ₀ + α) = F. It does not cancel the moment: F L3 sin α about the
joint (plus the gravity moments) remains, so q̈₀ ≠ 0 in the angles; the
operating point reports q̈₀.

Units are CGS throughout: cm, g, s, dyn, dyn·cm, rad; frequencies in Hz unless
a name says ``rad_s``.

This module holds the analysis only: operating point, linear model, undamped
and damped modes, frequency response, sensitivity and the JSON-ready
:func:`report`. The readable text table of a report is in
:mod:`moth.modal.text` (:func:`~moth.modal.text.format_report`); the figures
(mode shapes, pole map, Bode plot) are in :mod:`moth.modal.figures`.

Examples
--------
>>> from moth.model import params
>>> from moth.modal.analysis import linear_model, undamped_modes, PAPER_HZ
>>> lm = linear_model(params("fa", "regular"))
>>> modes = undamped_modes(lm)
>>> modes.kinds
('rigid', 'rigid', 'oscillatory', 'oscillatory')
>>> round(modes.lowest_nonzero_hz, 2), PAPER_HZ
(2.68, 1.99)
>>> red = undamped_modes(linear_model(params("fa", "reduced")))
>>> red.kinds[red.lowest_nonzero], round(red.lowest_nonzero_hz, 2)  # ω² < 0: signed Hz
('unstable', -2.29)
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.linalg

from moth import dynamics
from moth.generated import CONTROL_NAMES, STATE_NAMES
from moth.io import json_safe
from moth.model import ABDOMENS, Params
from moth.model import params as _default_params

__all__ = [
    "IMAG_TOL",
    "PAPER_HZ",
    "PAPER_POSE",
    "RIGID_TOL",
    "BodeResult",
    "DampedModes",
    "LinearModel",
    "OperatingPoint",
    "UndampedModes",
    "bode",
    "damped_modes",
    "format_frequency",
    "linear_model",
    "modes_of",
    "operating_point",
    "report",
    "sensitivity",
    "state_space",
    "undamped_modes",
]

#: The lowest fundamental frequency the paper reports [Hz] (appendix, after A.37).
PAPER_HZ = 1.99
#: The paper's pose (θ, φ) [rad] (A.34).
PAPER_POSE = (math.pi / 4, 5 * math.pi / 4)
#: A mode is rigid (zero frequency) when |ω²| ≤ RIGID_TOL · max|ω²| over the modes.
RIGID_TOL = 1e-9
#: An imaginary part of ω² with |Im ω²| ≤ IMAG_TOL · max|ω²| is rounding and is dropped.
IMAG_TOL = 1e-9
#: Residual |q̈₀| [cm/s², rad/s²] below which the operating point counts as an equilibrium.
_EQ_TOL = 1e-6

_OUTPUTS = STATE_NAMES + ("beta",)


# -- validation ---------------------------------------------------------------
#: Largest |angle| [rad] accepted for a pose (beyond it sin and cos lose their digits).
ANGLE_MAX = 1000.0


def _finite(name: str, value) -> float:
    from moth import validate

    return validate.number(name, value, low=-ANGLE_MAX, high=ANGLE_MAX, unit="rad")


def _check_params(p) -> Params:
    if p is None:
        return _default_params()
    if not isinstance(p, Params):
        raise ValueError(f"params: expected a moth.model.Params (from moth.model.params()), "
                         f"got {type(p).__name__}")
    return p


def _choice(name: str, value, options) -> int:
    if value not in options:
        raise ValueError(f"{name}: expected one of {', '.join(options)}, got {value!r}")
    return list(options).index(value)


# -- operating point ------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class OperatingPoint:
    """The state and control the model is linearised about.

    Attributes
    ----------
    state : ndarray, shape (8,)
        (x, y, θ, φ, ẋ, ẏ, θ̇, φ̇) [cm, rad, cm/s, rad/s]; positions and velocities zero.
    u : ndarray, shape (4,)
        (F [dyn], α [rad], τ_abdo [dyn·cm], τ_wing [dyn·cm]).
    theta, phi : float
        Pose angles [rad].
    thrust : bool
        Whether the hover thrust is on.
    forcing : ndarray, shape (4,)
        f(q₀, 0, u₀) [dyn, dyn, dyn·cm, dyn·cm], the unbalanced generalized effort.
    qdd0 : ndarray, shape (4,)
        q̈₀ = M⁻¹ f [cm/s², cm/s², rad/s², rad/s²]; zero only at an equilibrium.
    spring_deflection : float
        β − β_rest [rad] at the pose, with β = φ − θ − π and β_rest from ``Params``.
    """

    state: np.ndarray
    u: np.ndarray
    theta: float
    phi: float
    thrust: bool
    forcing: np.ndarray
    qdd0: np.ndarray
    spring_deflection: float

    @property
    def equilibrium(self) -> bool:
        """True if |q̈₀| ≤ 1e-6 in every coordinate."""
        return bool(np.all(np.abs(self.qdd0) <= _EQ_TOL))

    def as_dict(self) -> dict:
        """JSON-ready description (lists of floats)."""
        return {
            "state": self.state.tolist(), "state_names": list(STATE_NAMES),
            "u": self.u.tolist(), "control_names": list(CONTROL_NAMES),
            "theta": self.theta, "phi": self.phi, "thrust": self.thrust,
            "forcing": self.forcing.tolist(), "qdd0": self.qdd0.tolist(),
            "equilibrium": self.equilibrium, "spring_deflection": self.spring_deflection,
        }


def operating_point(theta: float = PAPER_POSE[0], phi: float = PAPER_POSE[1],
                    thrust: bool = False, params: Params | None = None) -> OperatingPoint:
    """The operating point of A.34, optionally with a body-fixed hover thrust.

    Parameters
    ----------
    theta, phi : float
        Head-thorax and abdomen angles from +x [rad]. Default π/4 and 5π/4.
    thrust : bool
        False: u = 0 (no wing force; the moth falls freely). True: F = (m1 + m2) g
        [dyn] at α = π/2 − θ [rad], so θ + α = π/2 and the force is vertical at the
        pose and balances the weight; τ_abdo = τ_wing = 0. The moment F L3 sin α
        about the joint is not balanced.
    params : Params, optional
        Model parameters; default ``moth.model.params()`` (fa, regular).

    Returns
    -------
    OperatingPoint

    Raises
    ------
    ValueError
        NaN/infinite/non-numeric ``theta`` or ``phi`` (the message names the field),
        or ``params`` not a :class:`moth.model.Params`.
    """
    theta = _finite("theta", theta)
    phi = _finite("phi", phi)
    if not isinstance(thrust, (bool, np.bool_)):
        raise ValueError(f"thrust: expected true or false, got {thrust!r}")
    p = _check_params(params)
    state = np.array([0.0, 0.0, theta, phi, 0.0, 0.0, 0.0, 0.0])
    if thrust:
        u = np.array([(p.m1 + p.m2) * p.g, math.pi / 2 - theta, 0.0, 0.0])
    else:
        u = np.zeros(4)
    f = dynamics.forcing(state, u, p)
    M = dynamics.mass_matrix(state[:4], p)
    qdd0 = np.linalg.solve(M, f)
    defl = (phi - theta - math.pi) - p.beta_rest
    return OperatingPoint(state=state, u=u, theta=theta, phi=phi, thrust=bool(thrust),
                          forcing=f, qdd0=qdd0, spring_deflection=float(defl))


# -- linear model ---------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class LinearModel:
    """M δq̈ + C δq̇ + K δq = B δu about an operating point, and its state-space form.

    Attributes
    ----------
    M : ndarray, shape (4, 4)
        Mass matrix M(q₀) [g, g·cm, g·cm²].
    C : ndarray, shape (4, 4)
        Damping −∂f/∂q̇ [g/s, g·cm/s, g·cm²/s].
    K : ndarray, shape (4, 4)
        Stiffness [dyn/cm, dyn, dyn·cm/rad]: −∂f/∂q (``k_convention="partial"``) or
        −∂f/∂q + ∂(M(q) q̈₀)/∂q (``"consistent"``).
    B : ndarray, shape (4, 4)
        Input matrix ∂f/∂u; columns F, α, τ_abdo, τ_wing.
    A : ndarray, shape (8, 8)
        [[0, I], [−M⁻¹K, −M⁻¹C]] [1/s, 1/s²].
    Bss : ndarray, shape (8, 4)
        [[0], [M⁻¹B]].
    op : OperatingPoint
    params : Params
    k_convention : {"partial", "consistent"}
    K_partial : ndarray, shape (4, 4)
        −∂f/∂q from the generated code (the recipe as written).
    K_inertial : ndarray, shape (4, 4)
        ∂(M(q) q̈₀)/∂q, central differences (step 1e-6 rad) of the generated M(q);
        zero at an equilibrium.
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    B: np.ndarray
    A: np.ndarray
    Bss: np.ndarray
    op: OperatingPoint
    params: Params
    k_convention: str
    K_partial: np.ndarray
    K_inertial: np.ndarray


def _inertial_stiffness(q0: np.ndarray, qdd0: np.ndarray, p: Params, h: float = 1e-6):
    out = np.zeros((4, 4))
    for j in range(4):
        dq = np.zeros(4)
        dq[j] = h
        out[:, j] = (dynamics.mass_matrix(q0 + dq, p) @ qdd0
                     - dynamics.mass_matrix(q0 - dq, p) @ qdd0) / (2 * h)
    return out


def linear_model(params: Params | None = None, theta: float = PAPER_POSE[0],
                 phi: float = PAPER_POSE[1], thrust: bool = False,
                 k_convention: str = "partial") -> LinearModel:
    """Linearise the model about :func:`operating_point` (A.35).

    Parameters
    ----------
    params : Params, optional
        Default ``moth.model.params()`` (fa, regular; spheroid inertia).
    theta, phi : float
        Pose [rad]; default the paper's π/4, 5π/4.
    thrust : bool
        Body-fixed hover thrust (see :func:`operating_point`).
    k_convention : {"partial", "consistent"}
        ``"partial"`` (default, the recipe as written): K = −∂f/∂q from the
        generated code, gravity's angle dependence included, the
        (∂M/∂q · q̈₀) δq term left out. ``"consistent"``: K plus that term, i.e.
        the linearisation about the accelerating (e.g. free-falling) trajectory.

    Returns
    -------
    LinearModel

    Raises
    ------
    ValueError
        Bad pose, params or ``k_convention``.
    """
    _choice("k_convention", k_convention, ("partial", "consistent"))
    p = _check_params(params)
    op = operating_point(theta, phi, thrust, p)
    M, C, K, B = dynamics.linearization(op.state, op.u, p)
    K_inertial = _inertial_stiffness(op.state[:4], op.qdd0, p)
    K_used = K + K_inertial if k_convention == "consistent" else K
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((4, 4)), np.eye(4)], [-Minv @ K_used, -Minv @ C]])
    Bss = np.vstack([np.zeros((4, 4)), Minv @ B])
    return LinearModel(M=M, C=C, K=K_used, B=B, A=A, Bss=Bss, op=op, params=p,
                       k_convention=k_convention, K_partial=K, K_inertial=K_inertial)


# -- undamped modes -------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class UndampedModes:
    """Solutions of K v = ω² M v, ascending in ω².

    Attributes
    ----------
    omega2 : ndarray, shape (n,)
        ω² [rad²/s²], real part (imaginary parts below IMAG_TOL · max|ω²| dropped).
    omega2_raw : ndarray, shape (n,), complex
        ω² as scipy.linalg.eig returned it, same order.
    frequencies_hz : ndarray, shape (n,)
        Signed frequencies [Hz]: √ω² / 2π for ω² > 0, exactly 0 for rigid modes and
        −√|ω²| / 2π for ω² < 0 (an unstable mode: e^{±2π|f| t}, an imaginary
        frequency |f| i Hz). For a complex ω² (possible only with a non-symmetric
        K), Re √ω² / 2π.
    kinds : tuple of str
        "rigid", "oscillatory", "unstable" (ω² < 0) or "complex" (Im ω² kept).
    shapes : ndarray, shape (n, n)
        Mode shapes in columns, mass-normalised (v̄ᵀ M v = 1), largest entry
        positive; the rigid ones M-orthonormalised among themselves (unless
        defective). Rows (x, y, θ, φ) as in ``names``.
    rigid_tol : float
        The relative tolerance on |ω²| that defined the rigid modes.
    defective : bool
        True if the rigid eigenvectors span fewer dimensions than there are rigid
        modes (a Jordan block at ω² = 0: a neutral mode that drifts linearly in time;
        with the hover thrust, a rigid tilt that feeds a horizontal acceleration g·tilt).
    names : tuple of str
        Coordinate names of the rows of ``shapes``.
    generalized : tuple of bool
        True where the shape is a generalized eigenvector of ω² = 0 (M⁻¹K v lies in
        the span of the true rigid eigenvectors, K v ≠ 0) rather than an eigenvector.
    """

    omega2: np.ndarray
    omega2_raw: np.ndarray
    frequencies_hz: np.ndarray
    kinds: tuple
    shapes: np.ndarray
    rigid_tol: float
    defective: bool
    names: tuple
    generalized: tuple = ()

    @property
    def lowest_nonzero(self) -> int | None:
        """Index of the non-rigid mode with the smallest |ω²| (stable or not), or None."""
        idx = [i for i, k in enumerate(self.kinds) if k != "rigid"]
        if not idx:
            return None
        return min(idx, key=lambda i: abs(self.omega2_raw[i]))

    @property
    def lowest_nonzero_hz(self) -> float | None:
        """Signed frequency [Hz] of :attr:`lowest_nonzero` (negative: unstable)."""
        i = self.lowest_nonzero
        return None if i is None else float(self.frequencies_hz[i])

    @property
    def lowest_oscillatory_hz(self) -> float | None:
        """Lowest frequency [Hz] among the oscillatory (ω² > 0) modes, or None."""
        f = [self.frequencies_hz[i] for i, k in enumerate(self.kinds) if k == "oscillatory"]
        return float(min(f)) if f else None


def format_frequency(f_hz, kind) -> str:
    """The project's one notation for a modal frequency, with its unit.

    An unstable mode (ω² < 0, signed frequency −√|ω²|/2π) is written as an
    imaginary frequency, the same in the text report, the JSON report and the figures.

    >>> format_frequency(-2.2897, "unstable"), format_frequency(2.6823, "oscillatory")
    ('2.290i Hz (unstable)', '2.682 Hz')
    >>> format_frequency(0.0, "rigid"), format_frequency(None, None)
    ('0 Hz (rigid)', '-')
    """
    if f_hz is None:
        return "-"
    if kind == "unstable":
        return f"{abs(f_hz):.3f}i Hz (unstable)"
    if kind == "rigid":
        return "0 Hz (rigid)"
    if kind == "complex":
        return f"{f_hz:.3f} Hz (complex ω²)"
    return f"{f_hz:.3f} Hz"


def modes_of(M, K, rigid_tol: float = RIGID_TOL, imag_tol: float = IMAG_TOL,
             names: tuple = STATE_NAMES[:4]) -> UndampedModes:
    """Undamped modes of any pair (M, K): scipy.linalg.eig(K, M), classified.

    Parameters
    ----------
    M : array, shape (n, n)
        Symmetric positive-definite mass matrix.
    K : array, shape (n, n)
        Stiffness matrix (may be non-symmetric, e.g. with a body-fixed thrust).
    rigid_tol, imag_tol : float
        Relative tolerances, see :data:`RIGID_TOL` and :data:`IMAG_TOL`.
    names : tuple of str
        Coordinate names.

    Returns
    -------
    UndampedModes
    """
    M = np.asarray(M, dtype=np.float64)
    K = np.asarray(K, dtype=np.float64)
    w2, V = scipy.linalg.eig(K, M)
    if not np.all(np.isfinite(w2)):
        raise ValueError("M is singular: the generalized eigenproblem has infinite eigenvalues")
    scale = max(float(np.max(np.abs(w2))), np.finfo(float).tiny)
    order = np.argsort(w2.real, kind="stable")
    w2, V = w2[order], V[:, order]
    kinds, freqs, omega2 = [], [], []
    for lam in w2:
        if abs(lam) <= rigid_tol * scale:
            kinds.append("rigid")
            freqs.append(0.0)
            omega2.append(lam.real)
        elif abs(lam.imag) > imag_tol * scale:
            kinds.append("complex")
            freqs.append(float(np.sqrt(complex(lam)).real / (2 * math.pi)))
            omega2.append(lam.real)
        elif lam.real > 0:
            kinds.append("oscillatory")
            freqs.append(math.sqrt(lam.real) / (2 * math.pi))
            omega2.append(lam.real)
        else:
            kinds.append("unstable")
            freqs.append(-math.sqrt(-lam.real) / (2 * math.pi))
            omega2.append(lam.real)
    any_complex = "complex" in kinds
    shapes = V if any_complex else V.real.copy()
    n = len(kinds)
    # mass-normalise, largest entry positive
    for j in range(n):
        v = shapes[:, j]
        v = v / np.sqrt(abs(np.conj(v) @ M @ v))
        k = int(np.argmax(np.abs(v)))
        if not any_complex and v[k] < 0:
            v = -v
        shapes[:, j] = v
    # M-orthonormal basis of the rigid subspace (eig returns an arbitrary one). If the
    # zero eigenvalue is defective, eig's vectors are (nearly) parallel; the basis is
    # then completed with generalized eigenvectors, null((M⁻¹K)^r), r = rigid count.
    rigid = [j for j, k in enumerate(kinds) if k == "rigid"]
    defective = False
    generalized = [False] * n
    if rigid and not any_complex:
        r = len(rigid)
        R = shapes[:, rigid]
        defective = np.linalg.matrix_rank(R, tol=1e-6) < r
        if defective:
            _, s_k, vh_k = np.linalg.svd(K)
            n_true = int(np.sum(s_k <= 1e-9 * s_k[0]))  # dim null(K): true eigenvectors
            A0 = np.linalg.solve(M, K)
            _, _, vh_p = np.linalg.svd(np.linalg.matrix_power(A0 / np.abs(A0).max(), r))
            # eig's own (independent) rigid vectors first, so the true eigenvectors lead
            R = np.hstack([R, vh_k[n - n_true:].T, vh_p[n - r:].T])
        basis = []
        for c in range(R.shape[1]):  # Gram–Schmidt in the M inner product
            v = R[:, c].copy()
            for b in basis:
                v -= (b @ M @ v) * b
            nv = math.sqrt(abs(v @ M @ v))
            if nv > 1e-6 * math.sqrt(abs(R[:, c] @ M @ R[:, c])):
                v = v / nv
                k = int(np.argmax(np.abs(v)))
                basis.append(-v if v[k] < 0 else v)
            if len(basis) == r:
                break
        if len(basis) == r:
            shapes[:, rigid] = np.array(basis).T
            if defective:
                kn = np.linalg.norm(K, 2)
                for j in rigid:
                    v = shapes[:, j]
                    generalized[j] = bool(np.linalg.norm(K @ v) > 1e-9 * kn * np.linalg.norm(v))
    return UndampedModes(omega2=np.array(omega2), omega2_raw=w2,
                         frequencies_hz=np.array(freqs), kinds=tuple(kinds), shapes=shapes,
                         rigid_tol=rigid_tol, defective=bool(defective), names=tuple(names),
                         generalized=tuple(generalized))


def undamped_modes(lm: LinearModel, rigid_tol: float = RIGID_TOL) -> UndampedModes:
    """The undamped modal problem of A.36–A.37 for a :class:`LinearModel`.

    Solves K v = ω² M v with ``scipy.linalg.eig(K, M)`` (the same eigenvalues as
    M⁻¹K, without forming the inverse).

    Parameters
    ----------
    lm : LinearModel
    rigid_tol : float
        |ω²| ≤ rigid_tol · max|ω²| counts as a rigid (zero-frequency) mode.

    Returns
    -------
    UndampedModes
        Four modes ascending in ω²; negative ω² are kept and labelled "unstable"
        (signed frequency), never replaced by |ω²|.
    """
    return modes_of(lm.M, lm.K, rigid_tol=rigid_tol)


# -- damped modes -----------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class DampedModes:
    """Poles of the damped state-space model (python-control).

    Attributes
    ----------
    poles : ndarray, shape (8,), complex
        Eigenvalues of A [1/s], ascending in natural frequency.
    wn : ndarray, shape (8,)
        Natural frequencies |λ| [rad/s].
    zeta : ndarray, shape (8,)
        Damping ratios −Re λ / |λ| (NaN for a pole at 0).
    sys : control.StateSpace
        ss(A, Bss, I₈, 0): inputs F, α, τ_abdo, τ_wing; outputs the full state.
    """

    poles: np.ndarray
    wn: np.ndarray
    zeta: np.ndarray
    sys: object

    @property
    def wn_hz(self) -> np.ndarray:
        """Natural frequencies [Hz]."""
        return self.wn / (2 * math.pi)


def state_space(lm: LinearModel):
    """``control.ss(A, Bss, I₈, 0)`` with named inputs and states."""
    import control

    return control.ss(lm.A, lm.Bss, np.eye(8), np.zeros((8, 4)),
                      inputs=list(CONTROL_NAMES), outputs=list(STATE_NAMES),
                      states=list(STATE_NAMES))


def damped_modes(lm: LinearModel) -> DampedModes:
    """Poles, natural frequencies and damping ratios with ``control.damp``.

    Parameters
    ----------
    lm : LinearModel

    Returns
    -------
    DampedModes
    """
    import warnings

    import control

    sys = state_space(lm)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # zeta = 0/0 for poles at 0
        wn, zeta, poles = control.damp(sys, doprint=False)
    order = np.lexsort((np.asarray(poles).imag, np.asarray(wn)))
    return DampedModes(poles=np.asarray(poles)[order], wn=np.asarray(wn)[order],
                       zeta=np.asarray(zeta)[order], sys=sys)


# -- frequency response -------------------------------------------------------------
@dataclasses.dataclass(frozen=True)
class BodeResult:
    """Frequency response of one input–output pair.

    Attributes
    ----------
    input, output : str
    omega : ndarray, shape (n,)
        Angular frequencies [rad/s].
    magnitude : ndarray, shape (n,)
        |G(jω)| [output unit / input unit], e.g. rad/(dyn·cm) for τ_abdo → θ.
    phase : ndarray, shape (n,)
        Phase [rad], unwrapped along ω, shifted by a multiple of 2π so that the
        phase at the lowest frequency lies in [−π, π) (the same rule for every pair).

    The figure is :func:`moth.modal.figures.plot_bode`.
    """

    input: str
    output: str
    omega: np.ndarray
    magnitude: np.ndarray
    phase: np.ndarray

    @property
    def freq_hz(self) -> np.ndarray:
        """Frequencies [Hz]."""
        return self.omega / (2 * math.pi)


def bode(lm: LinearModel, input: str = "tau_abdo", output: str = "theta",
         omega=None) -> BodeResult:
    """Frequency response G(jω) from one control to one state (or β = φ − θ).

    Parameters
    ----------
    lm : LinearModel
    input : {"F", "alpha", "tau_abdo", "tau_wing"}
    output : {"x", "y", "theta", "phi", "xd", "yd", "thetad", "phid", "beta"}
    omega : array, shape (n,), optional
        Angular frequencies [rad/s], n > 2; default 400 points from 2π·0.1 to 2π·1000.

    Returns
    -------
    BodeResult

    Raises
    ------
    ValueError
        Unknown input or output name.
    """
    import control

    j = _choice("input", input, CONTROL_NAMES)
    i = _choice("output", output, _OUTPUTS)
    if omega is None:
        omega = 2 * math.pi * np.logspace(-1, 3, 400)
    omega = np.asarray(omega, dtype=np.float64)
    if omega.ndim != 1 or omega.size < 3 or not np.all(np.isfinite(omega)) or np.any(omega <= 0):
        raise ValueError("omega: expected a 1-D array of > 2 positive finite values [rad/s]")
    row = np.zeros((1, 8))
    if output == "beta":
        row[0, 2], row[0, 3] = -1.0, 1.0
    else:
        row[0, i] = 1.0
    sys = control.ss(lm.A, lm.Bss[:, [j]], row, np.zeros((1, 1)))
    resp = control.frequency_response(sys, omega)
    G = np.asarray(resp.complex).reshape(-1)
    mag = np.abs(G)
    phase = np.unwrap(np.angle(G))
    # one convention for every pair: the lowest frequency's phase in [−π, π) (so a double
    # integrator starts at −180°, never at +180° by the sign of a rounding error)
    phase -= 2 * math.pi * math.floor((phase[0] + math.pi) / (2 * math.pi) + 1e-9)
    return BodeResult(input=input, output=output, omega=omega, magnitude=mag, phase=phase)


def _lowest_text(modes) -> str:
    i = modes.lowest_nonzero
    return "-" if i is None else format_frequency(float(modes.frequencies_hz[i]), modes.kinds[i])


# -- sensitivity ------------------------------------------------------------------
def _row(label, p, lm, modes, **extra):
    return {
        "variant": label,
        "abdomen": p.abdomen, "abdomen_scale": p.abdomen_scale, "m2": p.m2,
        "inertia_formula": p.inertia_formula, "I1": p.I1, "I2": p.I2,
        "kappa": p.kappa, **extra,
        "frequencies_hz": [float(f) for f in modes.frequencies_hz],
        "kinds": list(modes.kinds),
        "lowest_nonzero_hz": modes.lowest_nonzero_hz,
        "lowest_nonzero_kind": (None if modes.lowest_nonzero is None
                                else modes.kinds[modes.lowest_nonzero]),
        "lowest_nonzero_text": _lowest_text(modes),
    }


def sensitivity(params: Params | None = None, theta: float = PAPER_POSE[0],
                phi: float = PAPER_POSE[1], kappa_factors=(0.5, 1.0, 2.0),
                abdomens=("regular", "reduced"), inertia_formulas=("spheroid", "paper"),
                thrusts=(False, True), variants: bool = True) -> list[dict]:
    """The lowest nonzero undamped frequency across modelling choices.

    The full factorial of κ factor × abdomen × inertia formula × thrust, all
    with the recipe's K (``k_convention="partial"``). With ``variants`` two more
    rows per abdomen at κ ×1, spheroid inertia, no thrust: the consistent K
    (∂M/∂q · q̈₀ added), and translation locked (M, K restricted to the (θ, φ)
    block, joint pinned).

    Parameters
    ----------
    params : Params, optional
        The base parameters (treatment, overrides); abdomen, abdomen_scale,
        inertia_formula and kappa are replaced row by row. Overridden I1/I2/m2
        stay overridden, so those rows then do not vary.
    theta, phi : float
        Pose [rad].
    kappa_factors : sequence of float
        Factors on the base κ.
    abdomens : sequence of {"regular", "reduced"}
    inertia_formulas : sequence of {"spheroid", "paper"}
    thrusts : sequence of bool
    variants : bool

    Returns
    -------
    list of dict
        One row each: ``variant``, ``abdomen``, ``abdomen_scale``, ``m2`` [g],
        ``inertia_formula``, ``I1``, ``I2`` [g·cm²], ``kappa`` [dyn·cm/rad],
        ``kappa_factor``, ``thrust``, ``frequencies_hz`` (signed, ascending),
        ``kinds``, ``lowest_nonzero_hz`` (signed), ``lowest_nonzero_kind``,
        ``lowest_nonzero_text`` (:func:`format_frequency`).
    """
    base = _check_params(params)
    _finite("theta", theta)
    _finite("phi", phi)
    rows = []
    for ab in abdomens:
        _choice("abdomen", ab, tuple(ABDOMENS))
        for form in inertia_formulas:
            for kf in kappa_factors:
                p = base.replace(abdomen=ab, abdomen_scale=ABDOMENS[ab], inertia_formula=form,
                                 kappa=base.kappa * _finite("kappa factor", kf))
                for th in thrusts:
                    lm = linear_model(p, theta, phi, bool(th))
                    rows.append(_row("recipe", p, lm, undamped_modes(lm), kappa_factor=kf,
                                     thrust=bool(th)))
        if variants:
            p = base.replace(abdomen=ab, abdomen_scale=ABDOMENS[ab], inertia_formula="spheroid")
            lm = linear_model(p, theta, phi, False, k_convention="consistent")
            rows.append(_row("K + dM/dq*qdd0", p, lm, undamped_modes(lm), kappa_factor=1.0,
                             thrust=False))
            lm = linear_model(p, theta, phi, False)
            locked = modes_of(lm.M[2:, 2:], lm.K[2:, 2:], names=STATE_NAMES[2:4])
            rows.append(_row("translation locked", p, lm, locked, kappa_factor=1.0,
                             thrust=False))
    return rows


# -- report ---------------------------------------------------------------------
def _assumptions(lm: LinearModel) -> dict:
    p, op = lm.params, lm.op
    g_theta = -p.m1 * p.g * p.L1 * math.sin(op.theta)
    g_phi = -p.m2 * p.g * p.L2 * math.sin(op.phi)
    a = {
        "masses": (f"A.26 with Table A2 densities: m1 = {p.m1:.4f} g (rho {p.rho1:g} g/cm^3 x "
                   f"(4/3) pi b1^2 a1), m2 = {p.m2:.4f} g (rho {p.rho2} x abdomen scale "
                   f"{p.abdomen_scale} = {p.abdomen} abdomen)"),
        "inertia_formula": (
            f"{p.inertia_formula}: I1 = {p.I1:.4f}, I2 = {p.I2:.4f} g*cm^2 about the centres; "
            + ("(1/5) M (a^2 + b^2), the solid spheroid (docs/decisions.md §D2; the published code)"
               if p.inertia_formula == "spheroid"
               else "(1/5) M b^2 (1 + a/b), A.27 as printed")),
        "kappa": f"{p.kappa:g} dyn*cm/rad (Table A2); eta = {p.eta:g} dyn*cm*s/rad",
        "gravity_term": (
            f"K = -df/dq at zero velocity keeps gravity's angle dependence: "
            f"K_theta,theta = kappa {g_theta:+.1f}, K_phi,phi = kappa {g_phi:+.1f} dyn*cm/rad "
            f"(-m g L sin of the pose angle). The pose is not an equilibrium: "
            f"qdd0 = M^-1 f = {np.round(op.qdd0, 3).tolist()} (x, y, theta, phi). "
            + ("The (dM/dq . qdd0) dq term is left out (recipe as written); "
               if lm.k_convention == "partial" else
               "The (dM/dq . qdd0) dq term is included (consistent linearisation); ")
            + "in free fall it cancels the gravity stiffness (see sensitivity)."),
        "pose": (f"x = y = 0, theta = {op.theta:.6f}, phi = {op.phi:.6f} rad, zero velocities "
                 f"(A.34); spring rest beta_rest = phi0 - theta0 - pi = {p.beta_rest:.6f} rad "
                 f"from Params, deflection at the pose {op.spring_deflection:.3g} rad"),
        "thrust": ("none: F = alpha = tau_abdo = tau_wing = 0 (the moth falls freely)"
                   if not op.thrust else
                   f"hover thrust fixed to the body: F = (m1 + m2) g = {op.u[0]:.2f} dyn at "
                   f"alpha = pi/2 - theta = {op.u[1]:.6f} rad (vertical at the pose, "
                   f"balances the weight); it rotates with theta, adding K_x,theta = "
                   f"F sin(theta + alpha) = {op.u[0]:.2f} dyn; unbalanced moment "
                   f"F L3 sin(alpha) = {op.u[0] * p.L3 * math.sin(op.u[1]):.1f} dyn*cm "
                   f"about the joint (L3 = {p.L3} cm, {p.treatment})"),
        "damping": ("C: the joint damper eta, plus the drag linearised at rest, which is zero "
                    "(every drag term is ~ xd|xd|, slope 0 at v = 0 with the v_eps regulariser)"),
        "eigenproblem": (f"scipy.linalg.eig(K, M), same eigenvalues as M^-1 K (A.36-A.37); "
                         f"f = sqrt(omega^2)/2pi; rigid if |omega^2| <= {RIGID_TOL:g} "
                         f"max|omega^2|; omega^2 < 0 is reported as unstable with the signed "
                         f"frequency -sqrt(|omega^2|)/2pi, never as |omega^2|"),
        "k_convention": lm.k_convention,
        "treatment": p.treatment,
        "decisions": ("docs/decisions.md §D10 (the recipe as written), §D2 (inertia), "
                      "§D3 (drag), §D4 (masses, spring rest angle)"),
    }
    return a


def report(params: Params | None = None, theta: float = PAPER_POSE[0],
           phi: float = PAPER_POSE[1], thrust: bool = False, k_convention: str = "partial",
           include_sensitivity: bool = True) -> dict:
    """Everything the modal analysis finds, JSON-ready.

    Parameters
    ----------
    params : Params, optional
    theta, phi : float
        Pose [rad].
    thrust : bool
    k_convention : {"partial", "consistent"}
    include_sensitivity : bool
        Also run :func:`sensitivity` (about 30 small eigenproblems).

    Returns
    -------
    dict
        ``frequencies_hz`` (4, signed, ascending in ω²), ``kinds``, ``omega2``
        [rad²/s²], ``lowest_nonzero_hz`` (signed), ``lowest_nonzero_kind``,
        ``lowest_nonzero_text`` and ``frequencies_text`` (:func:`format_frequency`:
        "2.290i Hz (unstable)"), ``lowest_oscillatory_hz``, ``paper_hz`` (1.99), ``mode_shapes`` (columns,
        mass-normalised), ``rigid_tol``, ``defective``, ``generalized``, ``M``, ``C``, ``K``, ``B``,
        ``K_inertial`` (4×4 nested lists), ``params`` (m1, m2, I1, I2, L1, L2, L3,
        kappa, eta, g, treatment, abdomen, inertia_formula), ``operating_point``,
        ``damped`` (``poles`` as [re, im], ``natural_frequencies_rad_s``,
        ``natural_frequencies_hz``, ``damping_ratios``; null for a pole at 0),
        ``assumptions`` and ``sensitivity``. NaN becomes null.
    """
    lm = linear_model(params, theta, phi, thrust, k_convention)
    modes = undamped_modes(lm)
    damped = damped_modes(lm)
    p = lm.params
    rep = {
        "paper_hz": PAPER_HZ,
        "frequencies_hz": modes.frequencies_hz,
        "kinds": list(modes.kinds),
        "omega2": modes.omega2,
        "lowest_nonzero_hz": modes.lowest_nonzero_hz,
        "lowest_nonzero_kind": (None if modes.lowest_nonzero is None
                                else modes.kinds[modes.lowest_nonzero]),
        "lowest_nonzero_text": _lowest_text(modes),
        "frequencies_text": [format_frequency(f, k) for f, k in zip(modes.frequencies_hz,
                                                                     modes.kinds)],
        "lowest_oscillatory_hz": modes.lowest_oscillatory_hz,
        "mode_shapes": modes.shapes.real if np.isrealobj(modes.shapes) else
        [[[c.real, c.imag] for c in r] for r in modes.shapes],
        "coordinates": list(modes.names),
        "rigid_tol": RIGID_TOL,
        "defective": modes.defective,
        "generalized": list(modes.generalized),
        "M": lm.M, "C": lm.C, "K": lm.K, "B": lm.B, "K_inertial": lm.K_inertial,
        "k_convention": lm.k_convention,
        "params": {k: getattr(p, k) for k in ("m1", "m2", "I1", "I2", "L1", "L2", "L3",
                                              "kappa", "eta", "g", "treatment", "abdomen",
                                              "abdomen_scale", "inertia_formula")},
        "operating_point": lm.op.as_dict(),
        "damped": {
            "poles": [[float(z.real), float(z.imag)] for z in damped.poles],
            "natural_frequencies_rad_s": damped.wn,
            "natural_frequencies_hz": damped.wn_hz,
            "damping_ratios": damped.zeta,
        },
        "assumptions": _assumptions(lm),
        "sensitivity": (sensitivity(p, theta, phi) if include_sensitivity else []),
    }
    return json_safe(rep)
