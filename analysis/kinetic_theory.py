#!/usr/bin/python3
"""Kinetic-theory predictions for the randomly driven inelastic hard-sphere fluid, in numpy.

The same formulas as include/kickgas/theory.hpp / src/theory.cpp, derived in docs/theory.md, with
the paper's misprints corrected (docs/theory.md, "Corrections to the paper"). Equation labels are
the paper's \\label names (Pagonabarraga, Trizac, van Noije & Ernst, Phys. Rev. E 65, 011303
(2002), arXiv:cond-mat/0107570).

Units: sigma = 1, m = 1; reduced velocities c = v / v0, v0 = sqrt(2T/m). d is 2 or 3 (anything
else raises ValueError). "Molecular chaos" (mc) means f2 = chi f f with f the Sonine form
phi(c)[1 + a2 S2(c^2)]; a2 terms are first order, as in the paper. Every function accepts numpy
arrays where that makes sense.
"""
import math

import numpy as np

PI = math.pi
SQRT2 = math.sqrt(2.0)

# Molecular-chaos values by quadrature (docs/theory.md, "psi12 by quadrature"); the functions
# below recompute them, tests/analysis/test_analysis.py checks the agreement.
COS_PSI12_MC = {2: -0.2334062260, 3: -0.1609475708}
PSI12_DEG_MC = {2: 107.1300877, 3: 100.9188309}


def _dim(d):
    d = int(d)
    if d not in (2, 3):
        raise ValueError(f"kinetic_theory: dimension must be 2 or 3, got {d}")
    return d


# ---- Geometry and equilibrium structure ------------------------------------------------------

def omega_d(d):
    """Surface of the unit sphere, Omega_d = 2 pi^{d/2} / Gamma(d/2)."""
    d = _dim(d)
    return 2.0 * PI ** (0.5 * d) / math.gamma(0.5 * d)


def number_density(phi, d):
    """n = phi d / (Omega_d (sigma/2)^d)."""
    d = _dim(d)
    return np.asarray(phi, float) * d / (omega_d(d) * 0.5 ** d)


def chi_E(phi, d):
    """Enskog contact value (eq. vlcs): Verlet-Levesque (1 - 7phi/16)/(1 - phi)^2 in 2D,
    Carnahan-Starling (2 - phi)/(2 (1 - phi)^3) in 3D."""
    d = _dim(d)
    phi = np.asarray(phi, float)
    if d == 2:
        return (1.0 - 7.0 * phi / 16.0) / (1.0 - phi) ** 2
    return (2.0 - phi) / (2.0 * (1.0 - phi) ** 3)


def Z_elastic_reference(phi, d):
    """Elastic p/(nT): Henderson (2D) or Carnahan-Starling (3D); equals Z_E(1, phi, d)."""
    d = _dim(d)
    phi = np.asarray(phi, float)
    if d == 2:
        return (1.0 + phi * phi / 8.0) / (1.0 - phi) ** 2
    return (1.0 + phi + phi ** 2 - phi ** 3) / (1.0 - phi) ** 3


# ---- Collision frequency, damping, Enskog reference temperature ------------------------------

def omega0(T, phi, d):
    """Boltzmann collision frequency per particle, Omega_d n sigma^{d-1} sqrt(T/(pi m))
    (eq. omega-boltz)."""
    return omega_d(d) * number_density(phi, d) * np.sqrt(np.asarray(T, float) / PI)


def omegaE(T, phi, d):
    """Enskog collision frequency per particle, chi_E omega0(T) (eq. omega-Ensk)."""
    return chi_E(phi, d) * omega0(T, phi, d)


def gamma0(alpha, d):
    """Dimensionless damping constant (1 - alpha^2)/(2d) (below eq. gammadef)."""
    d = _dim(d)
    alpha = np.asarray(alpha, float)
    return (1.0 - alpha * alpha) / (2.0 * d)


def Gamma_E(T, alpha, phi, d):
    """Enskog energy-loss rate 2 gamma0 omega_E(T) T (eq. gamma-Ensk)."""
    return 2.0 * gamma0(alpha, d) * omegaE(T, phi, d) * np.asarray(T, float)


def T_E(xi0_squared, alpha, phi, d):
    """Enskog reference temperature (eq. T-Ensk); needs alpha < 1."""
    den = 2.0 * gamma0(alpha, d) * omega_d(d) * chi_E(phi, d) * number_density(phi, d)
    return (np.asarray(xi0_squared, float) * math.sqrt(PI) / den) ** (2.0 / 3.0)


def Z_E(alpha, phi, d):
    """Enskog compressibility factor p_E/(nT) = 1 + 2^{d-2} (1 + alpha) chi_E phi (eq. pressmc)."""
    d = _dim(d)
    alpha = np.asarray(alpha, float)
    return 1.0 + 2.0 ** (d - 2) * (1.0 + alpha) * chi_E(phi, d) * np.asarray(phi, float)


def Z_mc(alpha, phi, chi, d):
    """Molecular-chaos pressure p_mc/(nT) = 1 + 2^{d-2} (1 + alpha) chi phi (eq. pressmc) for a
    given contact value chi (chi_E, the static Y(-) or the dynamic chi(-))."""
    d = _dim(d)
    return 1.0 + 2.0 ** (d - 2) * (1.0 + np.asarray(alpha, float)) * np.asarray(chi, float) * \
        np.asarray(phi, float)


def Z_from_B22(B22, T_over_TE, alpha, phi, d):
    """p/(nT) from the measured B22. B22 = p^ex(T)/p^ex_E(T_E) (eq. B22 with correction 4 of
    docs/theory.md), p^ex_E(T_E) = n T_E (Z_E - 1), so p/(nT) = 1 + B22 (Z_E - 1) T_E/T."""
    return 1.0 + np.asarray(B22, float) * (Z_E(alpha, phi, d) - 1.0) / np.asarray(T_over_TE, float)


# ---- Sonine coefficient -----------------------------------------------------------------------

def a2_sonine(alpha, d):
    """a2 = 16 (1-alpha)(1-2alpha^2) / (73 + 56d - 24 alpha d - 105 alpha + 30 (1-alpha) alpha^2)
    (eq. a2, printed form confirmed)."""
    d = _dim(d)
    a = np.asarray(alpha, float)
    return 16.0 * (1.0 - a) * (1.0 - 2.0 * a * a) / (
        73.0 + 56.0 * d - 24.0 * a * d - 105.0 * a + 30.0 * (1.0 - a) * a * a)


def sonine_S2(c_squared, d):
    """S2(x) = x^2/2 - (d+2) x/2 + d(d+2)/8 at x = c^2 (eq. expansion)."""
    d = _dim(d)
    x = np.asarray(c_squared, float)
    return 0.5 * x * x - 0.5 * (d + 2.0) * x + d * (d + 2.0) / 8.0


# ---- Enskog hemisphere moments (Appendix) -----------------------------------------------------

def coll_avg_E_gn_cosm(n, m, d):
    """<g^n |cos theta|^m>^E_coll = 2^{n/2} Gamma((d+n+1)/2) Gamma((m+2)/2) / Gamma((d+m+1)/2)
    (eq. MEnm, correct as printed). Needs n > -(d+1), m > -2."""
    d = _dim(d)
    if n + d + 1 <= 0 or m <= -2:
        raise ValueError("coll_avg_E_gn_cosm diverges unless n > -(d+1) and m > -2")
    return 2.0 ** (0.5 * n) * math.gamma(0.5 * (d + n + 1)) * math.gamma(0.5 * (m + 2)) / \
        math.gamma(0.5 * (d + m + 1))


def reduced_moment_b(n, B_nm, T_over_TE):
    """b_nm = (T_E/T)^{n/2} B_nm (eq. a25)."""
    return np.asarray(T_over_TE, float) ** (-0.5 * n) * np.asarray(B_nm, float)


# Velocity correlations in terms of B_nm (Appendix; G independent of g with <G^2> = d/4).

def coll_c1_dot_c2_from_B(B11, B31, T_over_TE, d):
    """<c1.c2>_coll = d/4 - ((d+1)/4)(T_E/T) B31/B11 (eq. a16; 2D: eq. a24)."""
    d = _dim(d)
    return 0.25 * d - 0.25 * (d + 1.0) / np.asarray(T_over_TE, float) * np.asarray(B31, float) / \
        np.asarray(B11, float)


def coll_c1_squared_from_B(B11, B31, T_over_TE, d):
    """<c1^2>_coll = d/4 + ((d+1)/4)(T_E/T) B31/B11 (eq. a18; 2D: eq. a24)."""
    d = _dim(d)
    return 0.25 * d + 0.25 * (d + 1.0) / np.asarray(T_over_TE, float) * np.asarray(B31, float) / \
        np.asarray(B11, float)


def coll_c1_dot_c2_over_g_from_B(B01, B11, B21, T_over_TE, d):
    """<c1.c2/g>_coll = d Gamma(d/2)/(4 sqrt2 Gamma((d+1)/2)) sqrt(T/T_E) (B01/B11)
    [1 - (T_E/T) B21/B01] (eq. a19)."""
    d = _dim(d)
    t = np.asarray(T_over_TE, float)
    pref = d / (4.0 * SQRT2) * math.gamma(0.5 * d) / math.gamma(0.5 * (d + 1))
    return pref * np.sqrt(t) * B01 / B11 * (1.0 - B21 / (t * B01))


def coll_c1_dot_c2_over_abs_gn_from_B(B00, B11, B20, T_over_TE, d):
    """<c1.c2/|g cos theta|>_coll = (d/4) sqrt(pi/2) sqrt(T/T_E) (B00/B11)[1 - (T_E/T) B20/B00]
    (eq. a20, corrected: the paper prints B21/B01 in the bracket)."""
    d = _dim(d)
    t = np.asarray(T_over_TE, float)
    return 0.25 * d * math.sqrt(0.5 * PI) * np.sqrt(t) * B00 / B11 * (1.0 - B20 / (t * B00))


def c1_dot_c2_dyn_precollision_from_B(B00, B20, T_over_TE, d):
    """<c1.c2>^(-)_dyn = (d/4)[1 - (T_E/T) B20/B00] (eq. a23; 2D: eq. a27)."""
    d = _dim(d)
    return 0.25 * d * (1.0 - np.asarray(B20, float) / (np.asarray(T_over_TE, float) * B00))


def c1_dot_c2_dyn_from_B(B00, B20, B22, T_over_TE, alpha, d):
    """<c1.c2>_dyn = (d/4)[1 - (T_E/T) B20/B00] + ((1-alpha)/4)(T_E/T) B22/B00 (eq. a22, not
    re-derived in docs/theory.md; 2D: eq. a26). Enskog (all B = 1, T = T_E): (1 - alpha)/4."""
    t = np.asarray(T_over_TE, float)
    return c1_dot_c2_dyn_precollision_from_B(B00, B20, t, d) + \
        0.25 * (1.0 - np.asarray(alpha, float)) / t * np.asarray(B22, float) / np.asarray(B00, float)


# ---- Molecular-chaos collisional averages (eq. averages, any d, first order in a2) ------------

def coll_g_squared(a2, d):
    """<g^2>_coll = (d+1)(1 + a2/4)."""
    d = _dim(d)
    return (d + 1.0) * (1.0 + 0.25 * np.asarray(a2, float))


def coll_G_squared(a2, d):
    """<G^2>_coll = d/4 + (d+2) a2/16."""
    d = _dim(d)
    return 0.25 * d + (d + 2.0) * np.asarray(a2, float) / 16.0


def coll_gn_squared(a2, d):
    """<(g.s)^2>_coll = 2(1 + a2/4)."""
    _dim(d)
    return 2.0 * (1.0 + 0.25 * np.asarray(a2, float))


def coll_gstar_squared(alpha, a2, d):
    """<g*^2>_coll = <g^2> - 2(1 - alpha^2)(1 + a2/4) (correction 1: the paper drops the 2)."""
    alpha = np.asarray(alpha, float)
    return coll_g_squared(a2, d) - (1.0 - alpha * alpha) * coll_gn_squared(a2, d)


def coll_c1_squared(a2, d):
    """<c1^2>_coll = (2d+1)/4 + (2d+3) a2/16 (2D: (5/4)(1 + 7a2/20))."""
    return coll_G_squared(a2, d) + 0.25 * coll_g_squared(a2, d)


def coll_c1_dot_c2(a2, d):
    """<c1.c2>_coll = -(1/4)(1 - a2/4), any d."""
    return coll_G_squared(a2, d) - 0.25 * coll_g_squared(a2, d)


def coll_c1star_dot_c2star(alpha, a2, d):
    """<c1*.c2*>_coll = <c1.c2> + (1/2)(1 - alpha^2)(1 + a2/4)."""
    alpha = np.asarray(alpha, float)
    return coll_c1_dot_c2(a2, d) + 0.25 * (1.0 - alpha * alpha) * coll_gn_squared(a2, d)


def coll_impact_parameter(d):
    """<b>_coll = (d-1)/d (1/2 in 2D), independent of f."""
    d = _dim(d)
    return (d - 1.0) / d


def coll_abs_cos_theta(d):
    """<sqrt(1-b^2)>_coll = <|cos theta|> = Gamma(3/2)Gamma((d+1)/2)/Gamma((d+2)/2): pi/4, 2/3."""
    d = _dim(d)
    return math.gamma(1.5) * math.gamma(0.5 * (d + 1)) / math.gamma(0.5 * (d + 2))


# ---- psi12 (angle between c1 and c2) under molecular chaos, Maxwellian -----------------------

def _tanh_sinh(a, b, level=7, tau_max=3.5):
    """Tanh-sinh nodes and weights on [a, b], distance to the nearer endpoint computed directly."""
    h = 2.0 ** -level
    tau = np.arange(-tau_max, tau_max + 0.5 * h, h)
    u = 0.5 * PI * np.sinh(tau)
    w = h * 0.5 * (b - a) * 0.5 * PI * np.cosh(tau) / np.cosh(u) ** 2
    offset = (b - a) / (1.0 + np.exp(2.0 * np.abs(u)))
    x = np.where(tau < 0.0, a + offset, b - offset)
    keep = (x > a) & (x < b)
    return x[keep], w[keep]


def _psi_weight(t, psi, d):
    """W(t, psi) = sin^{d-1}t sin^{d-2}psi sqrt(1 - sin t cos psi), radicand written as a sum of
    non-negative terms (docs/theory.md)."""
    sq = np.sin(0.25 * PI - 0.5 * t)
    sh = np.sin(0.5 * psi)
    rad = 2.0 * sq * sq + 2.0 * np.sin(t) * sh * sh
    return np.sin(t) ** (d - 1) * np.sin(psi) ** (d - 2) * np.sqrt(rad)


def _psi_total_weight(d):
    d = _dim(d)
    om_dm1 = 2.0 * PI ** (0.5 * (d - 1)) / math.gamma(0.5 * (d - 1))
    return PI ** d * SQRT2 * math.gamma(0.5 * (d + 1)) * 2.0 ** d / (
        math.gamma(0.5 * d) * omega_d(d) * om_dm1 * math.gamma(d + 0.5))


def P_psi12(psi, d):
    """Density of psi12 on [0, pi] for colliding pairs, Maxwellian (quadrature over t)."""
    d = _dim(d)
    psi = np.atleast_1d(np.asarray(psi, float))
    t, w = _tanh_sinh(0.0, 0.5 * PI)
    inside = (psi >= 0.0) & (psi <= PI)
    out = np.zeros_like(psi)
    W = _psi_weight(t[None, :], psi[inside][:, None], d)
    out[inside] = (W * w[None, :]).sum(axis=1) / _psi_total_weight(d)
    return out


def P_cos_psi12(x, d):
    """Density of cos(psi12) on (-1, 1) (= P_psi12 / sin psi12; integrably divergent at +-1 in 2D)."""
    x = np.atleast_1d(np.asarray(x, float))
    out = np.zeros_like(x)
    inside = (x > -1.0) & (x < 1.0)
    psi = np.arccos(x[inside])
    out[inside] = P_psi12(psi, d) / np.sin(psi)
    return out


def coll_psi_average(h, d):
    """<h(psi12)>_coll under molecular chaos with a Maxwellian f, by nested tanh-sinh quadrature."""
    d = _dim(d)
    psi, wp = _tanh_sinh(0.0, PI)
    p = P_psi12(psi, d)
    return float((h(psi) * p * wp).sum() / (p * wp).sum())


def coll_cos_psi12(d):
    """<cos psi12>_coll, Maxwellian: -0.233406 (2D), -0.160948 (3D)."""
    return coll_psi_average(np.cos, d)


def coll_psi12_degrees(d):
    """<psi12>_coll in degrees, Maxwellian: 107.130 (2D), 100.919 (3D)."""
    return coll_psi_average(lambda p: p * 180.0 / PI, d)


# ---- Molecular-chaos distributions (normalised to 1) -----------------------------------------

def P_relative_speed(g, a2, d):
    """P_r(g) = g^d e^{-g^2/2}/(2^{(d-1)/2} Gamma((d+1)/2)) [1 + (a2/16)(g^4 - 2(d+2) g^2
    + d(d+2) + 1)] (eq. b1, general d; 2D printed form correct)."""
    d = _dim(d)
    g = np.asarray(g, float)
    g2 = g * g
    maxwell = np.where(g >= 0.0, np.abs(g) ** d * np.exp(-0.5 * g2), 0.0) / (
        2.0 ** (0.5 * (d - 1)) * math.gamma(0.5 * (d + 1)))
    return maxwell * (1.0 + a2 / 16.0 * (g2 * g2 - 2.0 * (d + 2.0) * g2 + d * (d + 2.0) + 1.0))


def P_cm_speed(G, a2, d):
    """P_CM(G) = 2^{d/2+1}/Gamma(d/2) G^{d-1} e^{-2G^2} [1 + a2 (G^4 - (d+2)(d-1)G^2/(2d)
    + (d^2-4)/16)] (eq. b2, general d; 2D printed form correct)."""
    d = _dim(d)
    G = np.asarray(G, float)
    G2 = G * G
    maxwell = np.where(G >= 0.0, 2.0 ** (0.5 * d + 1.0) / math.gamma(0.5 * d) *
                       np.abs(G) ** (d - 1) * np.exp(-2.0 * G2), 0.0)
    return maxwell * (1.0 + a2 * (G2 * G2 - (d + 2.0) * (d - 1.0) / (2.0 * d) * G2 + (d * d - 4.0) / 16.0))


def scaled_bessel_i(order, x, nodes=400):
    """e^{-x} I_order(x) for x >= 0, from (1/pi) int_0^pi e^{x (cos t - 1)} cos(order t) dt by the
    trapezoidal rule (exponentially convergent for this periodic integrand; no overflow)."""
    x = np.atleast_1d(np.asarray(x, float))
    t = np.linspace(0.0, PI, nodes + 1)
    w = np.full(t.shape, PI / nodes)
    w[0] = w[-1] = 0.5 * PI / nodes
    integrand = np.exp(x[:, None] * (np.cos(t)[None, :] - 1.0)) * np.cos(order * t)[None, :]
    return (integrand * w[None, :]).sum(axis=1) / PI


def P_colliding_speed(v, d):
    """Speed v = |c1| of a colliding particle, Maxwellian (eq. Pc_1):
    2D: sqrt2 v e^{-3v^2/2}[(1+v^2) I0(v^2/2) + v^2 I1(v^2/2)] (printed form correct);
    3D: sqrt2 e^{-v^2}[v^2 e^{-v^2}/sqrt(pi) + (v^3 + v/2) erf(v)]."""
    d = _dim(d)
    v = np.atleast_1d(np.asarray(v, float))
    out = np.zeros_like(v)
    ok = (v > 0.0) & (v * v < 1400.0)
    vv = v[ok]
    v2 = vv * vv
    if d == 2:
        x = 0.5 * v2
        out[ok] = SQRT2 * vv * np.exp(-v2) * ((1.0 + v2) * scaled_bessel_i(0, x) + v2 * scaled_bessel_i(1, x))
    else:
        erf = np.vectorize(math.erf)(vv)
        out[ok] = SQRT2 * np.exp(-v2) * (v2 * np.exp(-v2) / math.sqrt(PI) + (v2 * vv + 0.5 * vv) * erf)
    return out


def P_speed(c, a2, d):
    """Unconstrained speed distribution of the Sonine f: Omega_d c^{d-1} phi(c)[1 + a2 S2(c^2)]
    (eq. expansion; a2 = 0 gives the Maxwellian)."""
    d = _dim(d)
    c = np.asarray(c, float)
    maxwell = np.where(c >= 0.0, omega_d(d) * np.abs(c) ** (d - 1) * PI ** (-0.5 * d) * np.exp(-c * c), 0.0)
    return maxwell * (1.0 + a2 * sonine_S2(c * c, d))


def P_impact_parameter(b, d):
    """(d-1) b^{d-2} on [0, 1] (eqs. b33, b3): uniform in 2D, independent of f."""
    d = _dim(d)
    b = np.asarray(b, float)
    return np.where((b >= 0.0) & (b <= 1.0), (d - 1.0) * np.abs(b) ** (d - 2), 0.0)


def _erfcx(x):
    """e^{x^2} erfc(x) for x >= 0 (asymptotic series beyond x = 10)."""
    x = np.atleast_1d(np.asarray(x, float))
    out = np.empty_like(x)
    small = x < 10.0
    out[small] = np.exp(x[small] ** 2) * np.vectorize(math.erfc)(x[small])
    xl = x[~small]
    if xl.size:
        inv = 1.0 / (2.0 * xl * xl)
        term = np.ones_like(xl)
        s = np.ones_like(xl)
        for k in range(1, 7):
            term = term * -(2 * k - 1) * inv
            s = s + term
        out[~small] = s / (xl * math.sqrt(PI))
    return out


def P_c1_dot_c2(y, d):
    """Density of y = c1.c2 for colliding pairs, Maxwellian (closed form, docs/theory.md):
    2D: y >= 0: e^{-2y}/sqrt2; y < 0: 2 sqrt(2/pi) e^{2y}[sqrt(-y) + (sqrt(pi)/4) erfcx(2 sqrt(-y))].
    3D: y <= 0: e^{2y}(3/4 - 2y)/sqrt2; y > 0: e^{-2y}[3 sqrt(y) + (3/2 - 4y)(sqrt(pi)/2)
    erfcx(2 sqrt(y))]/sqrt(2 pi)."""
    d = _dim(d)
    y = np.atleast_1d(np.asarray(y, float))
    out = np.empty_like(y)
    sp = math.sqrt(PI)
    if d == 2:
        pos = y >= 0.0
        out[pos] = np.exp(-2.0 * y[pos]) / SQRT2
        r = np.sqrt(-y[~pos])
        out[~pos] = 2.0 * SQRT2 / sp * np.exp(2.0 * y[~pos]) * (r + 0.25 * sp * _erfcx(2.0 * r))
    else:
        neg = y <= 0.0
        out[neg] = np.exp(2.0 * y[neg]) * (0.75 - 2.0 * y[neg]) / SQRT2
        yp = y[~neg]
        r = np.sqrt(yp)
        out[~neg] = np.exp(-2.0 * yp) / math.sqrt(2.0 * PI) * (3.0 * r + (1.5 - 4.0 * yp) * 0.5 * sp * _erfcx(2.0 * r))
    return out


def bin_average(density, edges, points_per_bin=16):
    """Average of a density over each histogram bin (Gauss-Legendre), for comparing with counts."""
    edges = np.asarray(edges, float)
    x, w = np.polynomial.legendre.leggauss(points_per_bin)
    lo, hi = edges[:-1], edges[1:]
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    pts = mid[:, None] + half[:, None] * x[None, :]
    vals = np.asarray(density(pts.ravel()), float).reshape(pts.shape)
    return 0.5 * (vals * w[None, :]).sum(axis=1)


# ---- Paper reference data (MD measurements, not theory) --------------------------------------

# Table "recollision": R0 (noise-induced) and R1 (mediated by one third particle) in percent, at
# phi = 0.2, N = 5000 (the paper's MD, K not stated beyond "kicking frequency >> collision
# frequency").
PAPER_RECOLLISIONS = {  # alpha: (R0 %, R1 %)
    0.0: (52.0, 18.0),
    0.4: (14.0, 15.0),
    0.6: (4.0, 15.0),
    0.95: (0.15, 7.0),
    1.0: (0.0, 6.7),
}


# ---- The kinetic-theory reference of each observable in the result file ----------------------

# The cutoff scan of the averages of 1/|v12.n| (suffix _cutLABEL, cutoff in units of v_E;
# include/kickgas/observables/common.hpp).
CUTOFF_SCAN = (("0p1", 0.1), ("0p03", 0.03), ("0p01", 0.01), ("0p003", 0.003))


def reference_value(name, alpha, phi, d, xi0_squared=None, T_over_TE=None, injection_factor=1.0):
    """(value, basis) of the kinetic-theory reference for the result-file observable `name` at
    (alpha, phi), or None when there is none. `basis` names the approximation and equation.
    Enskog means molecular chaos with chi = chi_E at T = T_E (T_E = 1 in kickgas units); the
    collisional averages use a2 from eq. a2 to first order. B_nm and b_nm are 1 under Enskog
    (B_33 = 1 and B_11 = omega/omega_E hold exactly in the driven steady state).
    `injection_factor` is the injected power over N (d/2) m xi0^2: 1 - 1/N when the mean kick is
    removed (kickgas's default, which removes 1/N of the noise variance), else 1; the exact
    steady-state identities for B_33, Gamma and Gamma/Gamma_E carry it."""
    d = _dim(d)
    a2 = float(a2_sonine(alpha, d))
    chi = float(chi_E(phi, d))
    driven = alpha < 1.0
    refs = {
        "T_over_TE": (1.0, "Enskog: T = T_E (eq. T-Ensk)"),
        "omega_over_omegaE": (1.0, "Enskog: omega = omega_E (eq. omega-Ensk)"),
        "omega_over_omegaE_T": (1.0, "Enskog at the measured T: omega = omega_E(T) (eq. omega-Ensk)"),
        "Z": (float(Z_E(alpha, phi, d)), "Enskog p_E/(nT) = 1 + 2^{d-2}(1+alpha) chi_E phi (eq. pressmc)"),
        "energy_balance": (1.0, "exact steady state: collisional loss = injected power (eq. gammadef, B33)"),
        "a2": (a2, "first Sonine approximation (eq. a2)"),
        "g2_coll": (float(coll_g_squared(a2, d)), "molecular chaos (eq. averages)"),
        "G2_coll": (float(coll_G_squared(a2, d)), "molecular chaos (eq. averages)"),
        "gstar2_coll": (float(coll_gstar_squared(alpha, a2, d)), "molecular chaos (eq. averages, corrected: factor 2)"),
        "c1sq_coll": (float(coll_c1_squared(a2, d)), "molecular chaos (eq. averages)"),
        "c1c2_coll": (float(coll_c1_dot_c2(a2, d)), "molecular chaos (eq. averages)"),
        "c1starc2star_coll": (float(coll_c1star_dot_c2star(alpha, a2, d)), "molecular chaos (eq. averages)"),
        "cos_psi12_coll": (COS_PSI12_MC[d], "molecular chaos, Maxwellian (quadrature)"),
        "psi12_deg_coll": (PSI12_DEG_MC[d], "molecular chaos, Maxwellian (quadrature)"),
        "b_coll": (coll_impact_parameter(d), "molecular chaos: P(b) = (d-1) b^{d-2} (eq. b33)"),
        "sqrt1mb2_coll": (coll_abs_cos_theta(d), "molecular chaos (eq. b33)"),
        "c1c2_over_g_coll": (0.0, "molecular chaos: exactly 0"),
        "c1c2_over_gcos_coll": (0.0, "molecular chaos: exactly 0"),
        "Y": (chi, "elastic hard spheres at the same phi: chi_E (eq. vlcs)"),
        "Y_minus": (chi, "Enskog: chi_E (eq. vlcs)"),
        "Y_plus": (chi, "Enskog: chi_E (eq. vlcs)"),
        "chi_minus": (chi, "Enskog: chi(-) = chi_E B_00 with B_00 = 1 (eq. B00)"),
        "c1c2_contact": (0.0, "molecular chaos: no velocity correlations"),
        "c1c2_dyn_minus": (0.0, "Enskog (eq. a23 with B = 1, T = T_E)"),
        "c1c2_dyn": (0.25 * (1.0 - alpha), "Enskog (eq. a22 with B = 1, T = T_E): (1 - alpha)/4"),
        "gn2_coll": (float(coll_gn_squared(a2, d)), "molecular chaos: <(g.n)^2> = 2(1 + a2/4)"),
        "Gamma_over_GammaE": (float(injection_factor), "exact steady state: Gamma(T) = Gamma_E(T_E) (eq. B33), times the injection factor"),
        "p_over_pE": (1.0, "Enskog: p = p_E(T_E) (eqs. pressmc, T-Ensk)"),
        "pex_over_pexE": (1.0, "Enskog: B_22 = 1 (eq. B22, corrected)"),
    }
    for label, cut in CUTOFF_SCAN:
        refs["frac_gn_below_" + label] = (1.0 - math.exp(-0.5 * cut * cut),
                                          f"Enskog: P(|v12.n| < {cut:g} v_E) = 1 - exp(-x_c^2/2) "
                                          "(flux-weighted normal component)")
    if driven and T_over_TE is not None and T_over_TE > 0:
        refs["Gamma_over_GammaE_T"] = (float(injection_factor) * float(T_over_TE) ** -1.5,
                                       "exact steady state: (T_E/T)^{3/2} at the measured T (eq. ratio-gamma)")
    if not driven:
        for key in ("T_over_TE", "omega_over_omegaE", "energy_balance", "Gamma_over_GammaE", "p_over_pE",
                    "pex_over_pexE") + tuple("frac_gn_below_" + label for label, _ in CUTOFF_SCAN):
            refs.pop(key)
    for label, cut in CUTOFF_SCAN:
        if name.endswith("_cut" + label):
            ref = reference_value(name[:-len("_cut" + label)], alpha, phi, d, xi0_squared, T_over_TE, injection_factor)
            return None if ref is None else (ref[0], ref[1] + f"; 1/|v12.n| regularised below {cut:g} v_E")
    if driven and xi0_squared is not None:
        refs["Gamma"] = (float(injection_factor) * float(xi0_squared),
                         "exact steady state: Gamma = m xi0^2 (eq. gammadef), times the injection factor")
    if name in refs:
        return refs[name]
    if len(name) == 5 and name[0] in "Bb" and name[1] == "_" and name[3] == "_" and \
            name[2].isdigit() and name[4].isdigit():
        if name[0] == "B" and name[2:] == "3_3" and driven:
            return float(injection_factor), "exact: B_33 = Gamma(T)/Gamma_E(T_E) = 1 (eq. B33), times the injection factor (1 - 1/N with the mean kick removed)"
        return 1.0, "Enskog: M_nm = M^E_nm (eqs. a4, a25)"
    return None
