"""The simplified Calspan tyre model, seed 002 eqs. (29)-(38), with Table 2 (P185/70R13).

Source: F. Ahmad, K. Hudha, M. H. Harun, Jurnal Mekanikal 28 (2009) (seed 002), section 2.5,
eqs. (29)-(38) (S2:L499-571) and Table 2 (S2:L947-966), after Szostak et al. [36]; digest
``seed001_quartercar_seed002_14dof.md`` section 2.8.  US units (F in lbf, T_w in in, T_p in psi)::

    f(sig) = (C1 sig^3 + C2 sig^2 + (4/pi) sig) / (C1 sig^3 + C3 sig^2 + C4 sig + 1)      (29)
    a_p0 = 0.0768 sqrt(F_z F_ZT) / (T_w (T_p + 5))                                       (30)
    a_p = a_p0 (1 - K_a F_x / F_z)                                                       (31)
    K_s = (2 / a_p0^2) (A0 + A1 F_z - (A1/A2) F_z^2)                                     (32)
    K_c = (2 / a_p0^2) F_z (CS/FZ)                                                       (33)
    sig = (pi a_p^2 / (8 mu0 F_z)) sqrt(K_s^2 tan^2 a + K_c^2 (s/(1-s))^2)               (34)
    F_y / (mu F_z) = f(sig) K_s tan a / sqrt(K_s^2 tan^2 a + K_c'^2 s^2) + Y_g gamma     (35)
    F_x / (mu F_z) = f(sig) K_c' s / sqrt(K_s^2 tan^2 a + K_c'^2 s^2)                    (36)
    K_c' = K_c + (K_s - K_c) sqrt(sin^2 a + s^2 cos^2 a)                                 (37)
    mu = mu0 (1 - K_mu sqrt(sin^2 a + s^2 cos^2 a))                                      (38)

Reconstruction choices
----------------------
* Units (digest note 1, strongly supported): F_z is converted to lbf inside, Table 2 is in lbf,
  in, psi, per rad; the forces are converted back to N.  (The T_w, T_p, F_ZT of (30) cancel from
  every force; only (a_p/a_p0)^2 = (1 - K_a F_x/F_z)^2 remains.)
* (38): the OCR prints mu0 (1 - K_mu) sqrt(...); the parenthesis is read as
  mu0 (1 - K_mu sqrt(...)).  **K_mu is not in Table 2**: the default 0.124 is the value of an
  independent public reimplementation of the same equations (tungminhphan/traffic-intersection,
  components/car.py; digest section 2.8 note 5, [EXT]); set it to 0 for no friction fall-off.
* Axes.  The paper's slip s = (V - omega R)/V is positive braking and its F_x is braking-positive
  (eqs. 22-23, 27-28, 36), so s = -kappa and Fx = -F_x,Calspan.  Its F_y is proportional to
  +tan(alpha) with the paper's alpha, which would be destabilising (digest section 2.3), so the
  ISO-W force is Fy = -F_y,Calspan(alpha): positive alpha gives negative Fy.  The camber term is
  defined in ISO-W: Fy += mu F_z Y_g gamma (Y_g is not given: default 0).
* **The implicit contact-patch loop.**  (31) needs F_x, which (36) computes from a_p.  It is
  resolved by ``iterations`` fixed-point iterations unrolled symbolically, starting from
  F_x = 0 (a_p = a_p0): F_x^(k) = (36) with a_p(F_x^(k-1)).  The map contracts by about
  2 K_a mu f'(sig) sig = 0.05 or less per step; with the default 3 iterations the residual
  |F_x^(3) - F_x^(2)| / F_z is below 1.5e-3 and the error against the converged solution below
  5e-5 F_z over |s| <= 1, |alpha| <= 30 deg, F_z = 100..1500 lbf (tested at the check points).
  Each iteration repeats sigma six times in the expression *tree* (the DAG stays small; CSE
  and the CasADi translator share it), so keep ``iterations`` small.
* Regularisation (all with documented constants): the roots in (34) and (35)-(36) get
  + eps_K^2 with eps_K = 1e-6 (their unit, lbf/in^2 per unit slip; K_s ~ 2e5 there); the root
  in (37)-(38) gets + 1e-18; 1 - s in (34) is replaced by the smooth positive
  (x + sqrt(x^2 + 1e-12))/2, x = 1 - s, which equals 1 - s to a relative 1e-12/(4 x^2), so the
  locked wheel (kappa = -1) gives a large finite sigma (f -> 1).  Every force is finite and
  smooth at kappa = alpha = 0 (both roots regularised alike, so their ratio stays near 1).
* Requires F_z > 0 (a_p0 and sigma divide by F_z).
* Table 2 also lists A3 = 0.31 and A4 = -1877, which (29)-(38) do not use; they are kept as
  comments in the TOML file, not as parameters.
"""

from __future__ import annotations

import sympy as sp

from ...errors import CamberError
from ...parameters import ParameterSet
from ..base import Fz as FZ, TyreModel, alpha as ALPHA, gamma as GAMMA, kappa as KAPPA
from ._common import LBF, load_bundled, reg_sqrt, smooth_pos, source_symbols

__all__ = ["calspan", "calspan_f", "UNITS", "DEFAULT_ITERATIONS"]

#: source units of the parameters (Table 2 plus K_mu and Y_gamma)
UNITS = {"T_w": "in", "T_p": "psi", "F_ZT": "lbf", "C_1": "", "C_2": "", "C_3": "", "C_4": "",
         "A_0": "lbf/rad", "A_1": "1/rad", "A_2": "lbf", "K_a": "", "CS_FZ": "", "mu_0": "",
         "K_mu": "", "Y_gamma": "1/rad"}
DEFAULT_ITERATIONS = 3
_EPS_K = sp.Rational(1, 10**6)
_EPS_R = sp.Rational(1, 10**9)
_EPS_LOCK = sp.Rational(1, 10**6)


def calspan_f(sigma, C1, C2, C3, C4):
    """Calspan saturation function (29) of the composite slip.

    Parameters
    ----------
    sigma : sympy.Expr
        Composite slip [-].
    C1, C2, C3, C4 : sympy.Expr
        Table 2 constants [-].

    Returns
    -------
    sympy.Expr
        f = F_c / (mu F_z) [-]; f'(0) = 4/pi, f -> 1 as sigma -> infinity.
    """
    return ((C1 * sigma**3 + C2 * sigma**2 + 4 / sp.pi * sigma)
            / (C1 * sigma**3 + C3 * sigma**2 + C4 * sigma + 1))


def calspan(parameters: ParameterSet | None = None, *, iterations: int = DEFAULT_ITERATIONS
            ) -> TyreModel:
    """The Calspan model (29)-(38).

    Parameters
    ----------
    parameters : ParameterSet, optional
        The names of :data:`UNITS`, SI values (T_w [m], T_p [Pa], F_ZT [N], A_0 [N/rad], A_1
        [1/rad], A_2 [N], the rest dimensionless, Y_gamma [1/rad]).  Default: the bundled
        ``calspan_p185_70r13.toml`` (Table 2, K_mu = 0.124, Y_gamma = 0).
    iterations : int
        Evaluations of (36) in the fixed-point resolution of the contact-patch loop (31),
        >= 1; 1 means a_p = a_p0 (no K_a correction).

    Returns
    -------
    TyreModel
        ``'calspan'``; inputs (Fz [N], kappa [-], alpha [rad], gamma [rad]); outputs Fx, Fy [N]
        (ISO-W), ``mu`` [-], ``sigma`` [-] (composite slip of the last iteration) and
        ``Fx_residual`` [N], the change of Fx in the last iteration (ISO-W sign).
    """
    where = "calspan"
    if not isinstance(iterations, int) or isinstance(iterations, bool) or iterations < 1:
        raise CamberError(f"{where}: iterations must be a positive integer, got {iterations!r}")
    if parameters is None:
        parameters = load_bundled("calspan_p185_70r13.toml")
    q = source_symbols(parameters, UNITS, where)
    fz = FZ / LBF                                   # load [lbf]
    s = -KAPPA                                      # braking slip (eqs. 22-23)
    a = ALPHA                                       # see the module docstring for the sign
    ta = sp.tan(a)
    a_p0 = sp.Rational("0.0768") * sp.sqrt(fz * q["F_ZT"]) / (q["T_w"] * (q["T_p"] + 5))   # (30) [in]
    stiffness = q["A_0"] + q["A_1"] * fz - (q["A_1"] / q["A_2"]) * fz**2     # [lbf/rad]
    K_s = 2 / a_p0**2 * stiffness                                              # (32)
    K_c = 2 / a_p0**2 * fz * q["CS_FZ"]                                        # (33)
    r = reg_sqrt(sp.sin(a)**2 + s**2 * sp.cos(a)**2, _EPS_R)
    K_cp = K_c + (K_s - K_c) * r                                               # (37)
    mu = q["mu_0"] * (1 - q["K_mu"] * r)                                       # (38)
    root34 = reg_sqrt(K_s**2 * ta**2 + K_c**2 * (s / smooth_pos(1 - s, _EPS_LOCK))**2, _EPS_K)
    root36 = reg_sqrt(K_s**2 * ta**2 + K_cp**2 * s**2, _EPS_K)

    def force_ratio(fx_prev):
        a_p = a_p0 * (1 - q["K_a"] * fx_prev / fz)                             # (31)
        sigma = sp.pi * a_p**2 / (8 * q["mu_0"] * fz) * root34                 # (34)
        return sigma, calspan_f(sigma, q["C_1"], q["C_2"], q["C_3"], q["C_4"]) / root36

    fx_src = fx_before = sp.S.Zero                 # braking-positive F_x [lbf], F_x^(0) = 0
    for _ in range(iterations):
        fx_before = fx_src
        sigma, ratio = force_ratio(fx_src)
        fx_src = mu * fz * ratio * K_cp * s                                    # (36)
    fy_src = mu * fz * ratio * K_s * ta                                        # (35), camber aside
    fx = -fx_src * LBF                                                         # ISO-W [N]
    fy = -fy_src * LBF + mu * FZ * q["Y_gamma"] * GAMMA                        # ISO-W [N]
    return TyreModel(
        name=where, inputs=(FZ, KAPPA, ALPHA, GAMMA), parameters=parameters,
        outputs={"Fx": fx, "Fy": fy, "mu": mu, "sigma": sigma,
                 "Fx_residual": -(fx_src - fx_before) * LBF},
        description=("Calspan tyre model (seed 002, eqs. 29-38), lbf/in/psi inside, the "
                     f"contact-patch loop (31) unrolled as {iterations} fixed-point iterations; "
                     "K_mu default 0.124 from a public reimplementation (not in Table 2)."),
        source=("Ahmad, Hudha, Harun, Jurnal Mekanikal 28 (2009), seed 002, eqs. (29)-(38), "
                "Table 2; after Szostak et al. [36]"),
        options={"iterations": iterations})
