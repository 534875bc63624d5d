#pragma once
// Kinetic-theory predictions for the randomly driven inelastic hard-sphere fluid: Enskog reference
// state, Sonine coefficient a2, hemisphere moments M_nm, molecular-chaos collisional averages and
// distributions. Equation labels refer to Pagonabarraga, Trizac, van Noije & Ernst, Phys. Rev. E
// 65, 011303 (2002), arXiv:cond-mat/0107570; docs/theory.md derives every formula and lists the
// paper's misprints.
//
// Units: sigma = 1, m = 1. d is the dimension (2 or 3; anything else throws std::invalid_argument).
// Reduced velocities c = v / v0 with v0 = sqrt(2T/m); g = c1 - c2, G = (c1 + c2)/2, sigma-hat the unit
// contact vector, cos(theta) = g-hat . sigma-hat, b = sin(theta), psi12 the angle between c1 and c2.
// <A>_coll weights precollision pairs (g.s < 0) by |g.s| f2 (eq. collav). "Molecular chaos" (mc) means
// f2 = chi f(c1) f(c2) with f the Sonine form phi(c)[1 + a2 S2(c^2)] (eq. expansion); a2 terms are
// kept to first order, as in the paper.
namespace kickgas::theory {

// ---- Geometry and equilibrium structure ---------------------------------------------------------

// Omega_d = 2 pi^{d/2} / Gamma(d/2): surface of the unit sphere (2 pi in 2D, 4 pi in 3D).
double omega_d(int d);
// n = phi d / (Omega_d (sigma/2)^d), inverting phi = n (sigma/2)^d Omega_d / d (text below eq. vlcs).
double number_density(double phi, int d);
// chi_E: Verlet-Levesque (1 - 7 phi/16)/(1 - phi)^2 in 2D, Carnahan-Starling (2 - phi)/(2 (1 - phi)^3)
// in 3D (eq. vlcs).
double chi_E(double phi, int d);
// Elastic equation of state p/(nT) these chi_E belong to: Henderson (1 + phi^2/8)/(1 - phi)^2 in 2D,
// Carnahan-Starling (1 + phi + phi^2 - phi^3)/(1 - phi)^3 in 3D; equals Z_E(1, phi, d).
double Z_elastic_reference(double phi, int d);

// ---- Collision frequency, damping, Enskog reference temperature ----------------------------------

// Boltzmann collision frequency per particle, omega0 = Omega_d n sigma^{d-1} sqrt(T/(pi m))
// (eq. omega-boltz). Pair collisions per unit time in N particles: N omega / 2.
double omega0(double T, double phi, int d);
// Enskog collision frequency per particle, omega_E(T) = chi_E omega0(T) (eq. omega-Ensk; the paper's
// argument-free omega_E is omegaE(T_E)). a2 corrections neglected, as in the paper.
double omegaE(double T, double phi, int d);
// gamma0 = (1 - alpha^2)/(2d), the dimensionless damping constant (below eq. gammadef).
double gamma0(double alpha, int d);
// Gamma_E(T) = 2 gamma0 omega_E(T) T, the Enskog collisional energy-loss rate (eq. gamma-Ensk);
// (d/2) n Gamma is the energy lost per unit volume and time.
double Gamma_E(double T, double alpha, double phi, int d);
// Noise strength xi0^2 that makes T_E the Enskog reference temperature: m xi0^2 = Gamma_E(T_E)
// (eq. T-Ensk-implicit).
double xi0_squared_for_TE(double TE, double alpha, double phi, int d);
// Enskog compressibility factor p_E/(nT) = 1 + 2^{d-2} (1 + alpha) chi_E phi (eq. pressmc with
// chi = chi_E).
double Z_E(double alpha, double phi, int d);

// ---- Sonine coefficient ---------------------------------------------------------------------------

// a2 = 16 (1 - alpha)(1 - 2 alpha^2) / (73 + 56 d - 24 alpha d - 105 alpha + 30 (1 - alpha) alpha^2)
// (eq. a2; printed form confirmed by re-deriving the first Sonine approximation, docs/theory.md).
double a2_sonine(double alpha, int d);
// Second Sonine polynomial S2(x) = x^2/2 - (d+2) x/2 + d(d+2)/8 at x = c^2 (eq. expansion).
double sonine_S2(double c_squared, int d);

// ---- Enskog hemisphere moments (Appendix) --------------------------------------------------------

// <g^n |cos theta|^m>^E_coll = 2^{n/2} Gamma((d+n+1)/2) Gamma((m+2)/2) / Gamma((d+m+1)/2), reduced
// units, Maxwellian (printed eq. MEnm is correct; = M^E_{n+1,m+1}/M^E_11 / v0^n, eq. a1).
// Needs n > -(d+1), m > -2.
double coll_avg_E_gn_cosm(int n, int m, int d);
// ---- Velocity correlations expressed in B_nm (Appendix; assume G independent of g, <G^2> = d/4) ---

// <c1.c2>_coll = d/4 - ((d+1)/4)(T_E/T) B31/B11 (eq. a16).
double coll_c1_dot_c2_from_B(double B11, double B31, double T_over_TE, int d);
// <c1^2>_coll = d/4 + ((d+1)/4)(T_E/T) B31/B11 (eq. a18).
double coll_c1_squared_from_B(double B11, double B31, double T_over_TE, int d);
// <c1.c2/g>_coll = d Gamma(d/2)/(4 sqrt2 Gamma((d+1)/2)) sqrt(T/T_E) (B01/B11)[1 - (T_E/T) B21/B01]
// (eq. a19).
double coll_c1_dot_c2_over_g_from_B(double B01, double B11, double B21, double T_over_TE, int d);
// <c1.c2/|g cos|>_coll = (d/4) sqrt(pi/2) sqrt(T/T_E) (B00/B11)[1 - (T_E/T) B20/B00] (eq. a20; the paper
// prints B21/B01 inside the bracket, which is wrong).
double coll_c1_dot_c2_over_abs_gn_from_B(double B00, double B11, double B20, double T_over_TE, int d);
// <c1.c2>^(-)_dyn = <c1.c2 |g cos|^{-1}>/<|g cos|^{-1}> = (d/4)[1 - (T_E/T) B20/B00] (eq. a23).
double c1_dot_c2_dyn_precollision_from_B(double B00, double B20, double T_over_TE, int d);
// <c1.c2>_dyn = <c1.c2>^(-)_dyn + ((1 - alpha)/4)(T_E/T) B22/B00 (eq. a22, derived in
// docs/observables.md). Enskog (all B = 1, T = T_E): (1 - alpha)/4.
double c1_dot_c2_dyn_from_B(double B00, double B20, double B22, double T_over_TE, double alpha, int d);
// p/(nT) from the measured B22 = p_ex(T)/p_ex,E(T_E) (eq. B22 corrected, docs/theory.md #4):
// 1 + B22 (Z_E - 1) T_E/T.
double Z_from_B22(double B22, double T_over_TE, double alpha, double phi, int d);

// ---- Molecular-chaos collisional averages (eq. averages, general d, first order in a2) -----------

// <g^2>_coll = (d+1)(1 + a2/4).
double coll_g_squared(double a2, int d);
// <G^2>_coll = d/4 + (d+2) a2/16  (2D: (1/2)(1 + a2/2)).
double coll_G_squared(double a2, int d);
// <(g.s)^2>_coll = 2(1 + a2/4) (any d; = (2/(d+1)) <g^2>_coll exactly).
double coll_gn_squared(double a2, int d);
// <g*^2>_coll = <g^2>_coll - 2(1 - alpha^2)(1 + a2/4) (the paper drops the factor 2).
double coll_gstar_squared(double alpha, double a2, int d);
// <c1^2>_coll = <G^2> + <g^2>/4 = (2d+1)/4 + (2d+3) a2/16  (2D: (5/4)(1 + 7 a2/20)).
double coll_c1_squared(double a2, int d);
// <c1.c2>_coll = <G^2> - <g^2>/4 = -(1/4)(1 - a2/4) (any d).
double coll_c1_dot_c2(double a2, int d);
// <c1*.c2*>_coll = <c1.c2>_coll + (1/2)(1 - alpha^2)(1 + a2/4).
double coll_c1star_dot_c2star(double alpha, double a2, int d);
// <c1.c2/g>_coll and <c1.c2/|g.s|>_coll are exactly 0 under molecular chaos for any isotropic f (the
// sigma integral turns them into unconstrained averages of c1.c2), so no a2 term and no function.
// <b>_coll = (d-1)/d (from eq. b33; 1/2 in 2D), independent of f.
double coll_impact_parameter(int d);
// <sqrt(1-b^2)>_coll = <|cos theta|>_coll = Gamma(3/2) Gamma((d+1)/2)/Gamma((d+2)/2): pi/4 (2D), 2/3 (3D).
double coll_abs_cos_theta(int d);
// <cos psi12>_coll, Maxwellian (a2 = 0), by deterministic quadrature: -0.233406 (2D), -0.160948 (3D).
double coll_cos_psi12(int d);
// <psi12>_coll in degrees, Maxwellian: 107.130 (2D), 100.919 (3D).
double coll_psi12_degrees(int d);

// ---- Molecular-chaos distributions (normalised to 1 on their domain) ------------------------------

// Relative speed (eq. b1, general d): P_r(g) = g^d e^{-g^2/2}/(2^{(d-1)/2} Gamma((d+1)/2))
//   x [1 + (a2/16)(g^4 - 2(d+2) g^2 + d(d+2) + 1)]; 2D: sqrt(2/pi) g^2 e^{-g^2/2}[1 + a2(g^4-8g^2+9)/16].
double P_relative_speed(double g, double a2, int d);
// Centre-of-mass speed (eq. b2, general d): P_CM(G) = 2^{d/2+1}/Gamma(d/2) G^{d-1} e^{-2G^2}
//   x [1 + a2 (G^4 - (d+2)(d-1) G^2/(2d) + (d^2-4)/16)]; 2D: 4 G e^{-2G^2}[1 + a2(G^4 - G^2)].
double P_cm_speed(double G, double a2, int d);
// Speed v = |c1| of a colliding particle, Maxwellian (eq. Pc_1):
//   2D: sqrt2 v e^{-3v^2/2}[(1+v^2) I0(v^2/2) + v^2 I1(v^2/2)] (printed form correct);
//   3D: sqrt2 e^{-v^2}[v^2 e^{-v^2}/sqrt(pi) + (v^3 + v/2) erf(v)].
double P_colliding_speed(double v, int d);
// Unconstrained speed distribution of the Sonine f: Omega_d c^{d-1} pi^{-d/2} e^{-c^2} [1 + a2 S2(c^2)]
// (eq. expansion; a2 = 0 is the Maxwellian).
double P_speed(double c, double a2, int d);
// Impact parameter b = sin(theta): (d-1) b^{d-2} on [0, 1] (eqs. b33, b3), independent of f.
double P_impact_parameter(double b, int d);
// Density of psi12 on [0, pi], Maxwellian, by quadrature.
double P_psi12(double psi, int d);
// Density of x = cos(psi12) on [-1, 1] (= P_psi12 / sin psi12; integrably divergent at x = +-1 in 2D).
double P_cos_psi12(double x, int d);
// Density of y = c1.c2, Maxwellian (closed form; from the independence of g and G under the collisional
// weight: P(y) = int dg P_r(g) P_CM(G)/(2G) with G^2 = y + g^2/4).
double P_c1_dot_c2(double y, int d);
// Density of y = log10(|v12.n|/v_E) over collisions under Enskog at T = T_E: the flux-weighted normal
// component x = |g.n| (reduced at T_E) has density x e^{-x^2/2}, so P(y) = ln(10) x^2 e^{-x^2/2},
// x = 10^y; its distribution function is 1 - e^{-x^2/2}.
double P_log10_normal_speed(double y);
// Density of y = log10(v12/v_E) over collisions under Enskog at T = T_E: the flux-weighted speed
// u = v12/v_E has density u^d e^{-u^2/2} / c_d, c_d = 2^{(d-1)/2} Gamma((d+1)/2), so
// P(y) = ln(10) u^{d+1} e^{-u^2/2} / c_d, u = 10^y.
double P_log10_relative_speed(double y, int d);
// Fraction of collisions with |v12.n| < x v_E under Enskog at T_E: 1 - e^{-x^2/2}.
double fraction_normal_speed_below(double x);

}  // namespace kickgas::theory
