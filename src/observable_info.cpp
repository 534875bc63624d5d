// The table of what kickgas's series and histograms mean and what kinetic theory predicts for them
// (include/kickgas/observable_info.hpp). docs/observables.md gives the formulas of the statistics;
// this table must agree with it (tests/test_theory.cpp checks that every statistic a run writes
// has an entry).
#include "kickgas/observable_info.hpp"

#include <boost/math/quadrature/tanh_sinh.hpp>

#include <cmath>
#include <cstdio>
#include <functional>
#include <numbers>
#include <set>
#include <stdexcept>
#include <utility>

#include "kickgas/observables/common.hpp"
#include "kickgas/theory.hpp"

namespace kickgas {
namespace th = theory;

namespace {

// The paper's \labels and their numbers, as docs/theory.md lists them ("Equation numbers"). Two
// labels differ only by the "eq:" prefix: eq:omega-Ensk (9) is omega_E(T), omega-Ensk (19) is
// omega_E(T_E).
const std::map<std::string, std::string>& equation_numbers_by_label() {
  static const std::map<std::string, std::string> table{
      {"eq:fp", "1"},          {"eq:expansion", "2"},      {"eq:cumul", "3"},        {"eq:a2", "4"},
      {"eq:omegadef", "5"},    {"eq:mc", "6"},             {"eq:vlcs", "7"},         {"eq:g-min", "8"},
      {"eq:omega-Ensk", "9"},  {"eq:omega-boltz", "10"},   {"eq:collav", "11"},      {"eq:press", "12"},
      {"eq:pressmc", "13"},    {"eq:gammadef", "14"},      {"eq:gamma-Ensk", "15"},  {"T-Ensk-implicit", "16"},
      {"eq:T-Ensk", "17"},     {"eq:ratio-gamma", "18"},   {"omega-Ensk", "19"},     {"eq:g-min-coll", "20"},
      {"b1", "21"},            {"eq:b2", "22"},            {"eq:Pc_1", "23"},        {"eq:averages", "24"},
      {"a12", "25"},           {"b33", "26"},              {"b3", "27"},             {"Mnm", "28"},
      {"a4", "29"},            {"a1", "30"},               {"a5", "31"},             {"a6", "32"},
      {"B33", "33"},           {"B22", "34"},              {"B00", "35"},            {"eq:g-unc", "36"},
      {"sumY", "37"},          {"fluxcont", "38"},         {"unc-min", "39"},        {"Gnn", "40"},
      {"Guu", "41"},           {"a21", "42"},              {"w-appr-dyn", "43"},     {"a24", "44"},
      {"a25", "45"},           {"a26", "46"},              {"a27", "47"},            {"a3", "A.1"},
      {"MEnm", "A.2"},         {"a10", "A.3"},             {"a16", "A.4"},           {"a18", "A.5"},
      {"a19", "A.6"},          {"a20", "A.7"},             {"a22", "A.8"},           {"a23", "A.9"},
  };
  return table;
}

std::vector<PaperEquation> eqs(std::initializer_list<const char*> labels) {
  std::vector<PaperEquation> out;
  for (const char* label : labels) out.push_back(paper_equation(label));
  return out;
}

// Exact names. Units: sigma = m = 1 and T_E = 1, so "T_E" is a temperature, "omega_E" a rate
// (docs/observables.md, Conventions).
const std::map<std::string, ObservableInfo>& exact_table() {
  static const std::map<std::string, ObservableInfo> table{
      // thermo
      {"T", {"kinetic temperature 2K_cm/(d(N-1)), time average over the batch", "T_E", {}}},
      {"T_over_TE", {"T/T_E, the temperature over the Enskog reference temperature (driven only)", "1",
                     eqs({"eq:T-Ensk"})}},
      {"omega", {"collision frequency per particle, 2C/(N dt)", "sigma^-1 sqrt(T_E/m)", eqs({"eq:omegadef"})}},
      {"omega_over_omegaE", {"omega/omega_E(T_E) (driven only)", "1", eqs({"eq:omegadef", "omega-Ensk"})}},
      {"omega_over_omegaE_T", {"omega/omega_E(T), the Enskog frequency at the measured temperature", "1",
                               eqs({"eq:omegadef", "eq:omega-Ensk"})}},
      {"Z", {"compressibility factor p/(nT) from the collisional virial", "1", eqs({"eq:press"})}},
      {"energy_balance", {"collisional energy loss over the injected power", "1", eqs({"eq:gammadef", "B33"})}},
      {"a2", {"fourth cumulant <c^4>/(d(d+2)/4) - 1 of the velocity distribution, per static sample", "1",
              eqs({"eq:cumul"})}},
      // velocity
      {"a3", {"third Sonine coefficient <S3(c^2)>/N3 of the velocity distribution", "1", eqs({"eq:expansion"})}},
      {"f_c", {"histogram of the reduced speed |c| of every particle at the static samples", "1",
               eqs({"eq:expansion"})}},
      // rates
      {"Gamma", {"energy-loss rate per particle 2 sum dE_loss/(d N dt) (driven only)", "T_E omega_E",
                 eqs({"eq:gammadef"})}},
      {"Gamma_over_GammaE", {"Gamma/Gamma_E(T_E) (= B_3_3 exactly)", "1", eqs({"eq:gamma-Ensk", "B33"})}},
      {"Gamma_over_GammaE_T", {"Gamma/Gamma_E(T), the Enskog loss rate at the measured temperature", "1",
                               eqs({"eq:ratio-gamma"})}},
      {"p_over_pE", {"pressure over the Enskog pressure at T_E, Z T/(Z_E T_E)", "1", eqs({"eq:press", "eq:pressmc"})}},
      {"pex_over_pexE", {"excess pressure over its Enskog value at T_E (= B_2_2 exactly)", "1", eqs({"B22"})}},
      // moments
      {"P_log10_gn", {"histogram of log10(|v12.n|/v_E) over collisions", "1", eqs({"eq:collav"})}},
      {"P_log10_g", {"histogram of log10(v12/v_E) over collisions", "1", eqs({"eq:collav"})}},
      // collisional
      {"g2_coll", {"collisional average <g^2> of the reduced relative velocity", "1", eqs({"eq:averages"})}},
      {"G2_coll", {"collisional average <G^2> of the reduced centre-of-mass velocity", "1", eqs({"eq:averages"})}},
      {"gstar2_coll", {"collisional average <g*^2> of the postcollision relative velocity", "1",
                       eqs({"eq:averages"})}},
      {"gn2_coll", {"collisional average <(g.n)^2>", "1", eqs({"eq:averages", "eq:gammadef"})}},
      {"c1sq_coll", {"collisional average <(c1^2 + c2^2)/2>", "1", eqs({"eq:averages"})}},
      {"c1c2_coll", {"collisional average <c1.c2>", "1", eqs({"eq:averages"})}},
      {"c1starc2star_coll", {"collisional average <c1*.c2*> of the postcollision velocities", "1",
                             eqs({"eq:averages"})}},
      {"cos_psi12_coll", {"collisional average <cos psi12>, psi12 the angle between c1 and c2", "1",
                          eqs({"eq:averages"})}},
      {"psi12_deg_coll", {"collisional average <psi12>", "degree", eqs({"eq:averages"})}},
      {"b_coll", {"collisional average <b> of the impact parameter b = sin theta", "sigma", eqs({"b33"})}},
      {"sqrt1mb2_coll", {"collisional average <sqrt(1 - b^2)> = <|cos theta|>", "1", eqs({"b33"})}},
      {"c1c2_over_g_coll", {"collisional average <c1.c2/|g|>", "1", eqs({"a19"})}},
      {"c1c2_over_gcos_coll", {"collisional average <c1.c2/|g.n|> (plain mean)", "1", eqs({"a20"})}},
      {"P_g", {"histogram of the reduced relative speed |g| of colliding pairs", "1", eqs({"b1"})}},
      {"P_G", {"histogram of the reduced centre-of-mass speed |G| of colliding pairs", "1", eqs({"eq:b2"})}},
      {"P_v", {"histogram of the reduced speeds |c1|, |c2| of colliding particles", "1", eqs({"eq:Pc_1"})}},
      {"P_b", {"histogram of the impact parameter b = sin theta of colliding pairs", "1", eqs({"b33", "b3"})}},
      {"P_cos_psi12", {"histogram of cos psi12 of colliding pairs", "1", eqs({"eq:collav"})}},
      {"P_c1c2", {"histogram of c1.c2 of colliding pairs", "1", eqs({"eq:collav"})}},
      // structure
      {"Y", {"static contact value of g(r), quadratic fit through the fine bins at r = sigma", "1",
             eqs({"eq:g-unc", "sumY"})}},
      {"Y_minus", {"static contact value of g(-)(r), approaching pairs", "1", eqs({"eq:g-unc", "sumY"})}},
      {"Y_plus", {"static contact value of g(+)(r), receding pairs", "1", eqs({"eq:g-unc", "sumY"})}},
      {"Y_fit_systematic", {"Y from the first 15 fine bins minus Y: the fit-range systematic", "1", {}}},
      {"c1c2_contact", {"static velocity correlation <c1.c2>(r -> sigma)", "1", eqs({"a21", "Guu"})}},
      {"chi_minus", {"dynamic precollision contact value chi(-) from the collision rate (plain mean)", "1",
                     eqs({"eq:g-min-coll", "B00"})}},
      {"c1c2_dyn_minus", {"dynamic precollision velocity correlation <c1.c2>(-)_dyn (plain mean)", "1",
                          eqs({"a23"})}},
      {"c1c2_dyn", {"dynamic velocity correlation at contact <c1.c2>_dyn (plain mean)", "1", eqs({"a22"})}},
      {"static_samples", {"static samples in the batch (normalisation of the contact histograms)", "1", {}}},
      {"contact_pairs_log", {"histogram of log10(r - sigma) of all pairs near contact", "1", eqs({"eq:g-unc"})}},
      {"contact_pairs_log_minus", {"histogram of log10(r - sigma) of approaching pairs near contact", "1",
                                   eqs({"eq:g-unc"})}},
      // recollisions (and the pair scene's R0)
      {"R0", {"fraction of collisions that are noise-induced recollisions", "1", {}}},
      {"R1", {"fraction of collisions that recollide after one collision with a third particle", "1", {}}},
      // pair scene (kickgas pair)
      {"pair_collisions", {"mean number of collisions of the pair per trial", "1", eqs({"eq:collav"})}},
      {"pair_multiple_fraction", {"fraction of trials with more than one collision", "1", {}}},
      {"pair_alpha_eff", {"effective restitution <-g_out.n0/g_in.n0>, kicks removed", "1", {}}},
      {"pair_alpha_eff_end", {"effective restitution <-g_end.n0/g_in.n0>, kicks included", "1", {}}},
      {"pair_energy_loss", {"mean energy lost in the pair's collisions per trial", "T_E", eqs({"eq:gammadef"})}},
      {"pair_inelasticity_eff", {"effective inelasticity sum dE / sum (g_in.n0)^2/4", "1", eqs({"eq:T-Ensk"})}},
      {"pair_deflection", {"mean angle between g_in and g_out", "rad", {}}},
      {"pair_duration", {"mean trial duration times omega_E", "1", eqs({"omega-Ensk"})}},
      {"pair_incoming_gn_squared", {"mean (g_in.n0)^2 of the first collisions", "T_E", eqs({"eq:collav"})}},
      {"pair_incoming_b", {"mean impact parameter of the first collisions", "sigma", eqs({"b33"})}},
      {"pair_n", {"histogram of the number of collisions per trial", "1", {}}},
      {"pair_interval_log10", {"histogram of log10(omega_E x time between successive collisions of a trial)", "1",
                               {}}},
      {"pair_incoming", {"histogram of the (|g_in.n0|, b) cell of the first collisions", "1", eqs({"eq:collav"})}},
      {"pair_kernel", {"histogram of the outgoing relative velocity per incoming cell", "1", {}}},
  };
  return table;
}

std::optional<double> mean_of(const std::map<std::string, double>& means, const std::string& name) {
  auto it = means.find(name);
  if (it == means.end() || !std::isfinite(it->second)) return std::nullopt;
  return it->second;
}

// "B_3_1" -> (3, 1): B_n_m and b_n_m with single digits.
bool moment_indices(const std::string& name, char letter, int& n, int& m) {
  if (name.size() != 5 || name[0] != letter || name[1] != '_' || name[3] != '_') return false;
  if (name[2] < '0' || name[2] > '9' || name[4] < '0' || name[4] > '9') return false;
  n = name[2] - '0';
  m = name[4] - '0';
  return true;
}

// The statistics with a cutoff scan NAME_cut0p1 ... (plain means of 1/|v12.n|; docs/observables.md,
// "Heavy tails").
bool has_cutoff_scan(const std::string& base) {
  if (base == "chi_minus" || base == "c1c2_dyn_minus" || base == "c1c2_dyn" || base == "c1c2_over_gcos_coll") return true;
  int n = 0, m = 0;
  return moment_indices(base, 'B', n, m) && m == 0;
}

// The index of the cutoff when name is a cutoff-scan variant of a statistic that has one.
std::optional<int> cutoff_index(const std::string& name) {
  for (int j = 0; j < obs::kCutoffs; ++j) {
    const std::string suffix = obs::cutoff_suffix(j);
    if (name.size() > suffix.size() && name.compare(name.size() - suffix.size(), suffix.size(), suffix) == 0 &&
        has_cutoff_scan(name.substr(0, name.size() - suffix.size())))
      return j;
  }
  return std::nullopt;
}

std::string six_digits(double v) {  // for sentences: "0.998", "0.003"
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

Reference reference_of(double value, const char* kind, const char* temperature, std::vector<PaperEquation> equations,
               std::string formula) {
  Reference r;
  r.value = value;
  r.kind = kind;
  r.temperature = temperature;
  r.equations = std::move(equations);
  std::string where;
  for (const auto& e : r.equations) where += (where.empty() ? "" : ", ") + e.label + " (" + e.number + ")";
  r.basis = std::string(kind) + (r.temperature == "any" ? "" : " at T = " + r.temperature) + ": " + formula +
            (where.empty() ? "" : " [" + where + "]");
  return r;
}

// The tanh-sinh rule resolves the integrable endpoint singularities of P_cos_psi12 in 2D.
template <class F>
double bin_average(F&& f, double a, double b) {
  thread_local boost::math::quadrature::tanh_sinh<double> rule;  // as in theory.cpp: one table per thread
  return rule.integrate(f, a, b, 1e-10) / (b - a);
}

}  // namespace

PaperEquation paper_equation(const std::string& label) {
  const auto& table = equation_numbers_by_label();
  auto it = table.find(label);
  if (it == table.end()) throw std::invalid_argument("paper_equation: no equation labelled " + label);
  return {label, it->second};
}

std::string equation_labels(const std::vector<PaperEquation>& equations) {
  std::string out;
  for (const auto& e : equations) out += (out.empty() ? "" : ", ") + e.label;
  return out;
}

std::string equation_numbers(const std::vector<PaperEquation>& equations) {
  std::string out;
  for (const auto& e : equations) out += (out.empty() ? "(" : ", (") + e.number + ")";
  return out;
}

std::optional<ObservableInfo> observable_info(const std::string& name) {
  const auto& table = exact_table();
  if (auto it = table.find(name); it != table.end()) return it->second;
  int n = 0, m = 0;
  if (moment_indices(name, 'B', n, m))
    return ObservableInfo{"reduced hemisphere moment B_nm = M_nm(T)/M^E_nm(T_E) with n = " + std::to_string(n) +
                              ", m = " + std::to_string(m) + (m == 0 ? " (plain mean)" : ""),
                          "1", eqs({"a4", "a6", "Mnm"})};
  if (moment_indices(name, 'b', n, m))
    return ObservableInfo{"reduced hemisphere moment b_nm = M_nm(T)/M^E_nm(T) = (T_E/T)^{n/2} B_nm with n = " +
                              std::to_string(n) + ", m = " + std::to_string(m),
                          "1", eqs({"a25"})};
  if (name.rfind("frac_gn_below_", 0) == 0) {
    for (int j = 0; j < obs::kCutoffs; ++j)
      if (name == std::string("frac_gn_below_") + obs::kCutoffLabels[static_cast<std::size_t>(j)])
        return ObservableInfo{"fraction of collisions with |v12.n| below " +
                                  six_digits(obs::kNormalSpeedCutoffs[static_cast<std::size_t>(j)]) + " v_E",
                              "1", eqs({"eq:collav"})};
    return std::nullopt;
  }
  if (name.rfind("n_contact_1em", 0) == 0 && name.size() == 14 && name[13] >= '1' && name[13] <= '6')
    return ObservableInfo{"mean number of neighbours with r - sigma < 1e-" + name.substr(13) +
                              " (cumulative contact excess)",
                          "1", eqs({"eq:g-unc"})};
  if (auto j = cutoff_index(name)) {
    const std::string base = name.substr(0, name.size() - obs::cutoff_suffix(*j).size());
    auto info = observable_info(base);
    info->description = info->description.substr(0, info->description.find(" (plain mean)")) +
                        ", with 1/|v12.n| replaced by 2/x_c below x_c = " +
                        six_digits(obs::kNormalSpeedCutoffs[static_cast<std::size_t>(*j)]) + " v_E";
    return info;
  }
  return std::nullopt;
}

std::vector<std::string> observable_names() {
  std::set<std::string> names;
  for (const auto& [name, info] : exact_table()) names.insert(name);
  for (int n = 0; n <= 4; ++n)
    for (int m = 0; m <= 4; ++m)
      for (const char* letter : {"B_", "b_"}) names.insert(letter + std::to_string(n) + "_" + std::to_string(m));
  for (int M = 1; M <= 6; ++M) names.insert("n_contact_1em" + std::to_string(M));
  const std::set<std::string> bases = names;
  for (int j = 0; j < obs::kCutoffs; ++j) {
    names.insert(std::string("frac_gn_below_") + obs::kCutoffLabels[static_cast<std::size_t>(j)]);
    for (const auto& base : bases)
      if (has_cutoff_scan(base)) names.insert(base + obs::cutoff_suffix(j));
  }
  return {names.begin(), names.end()};
}

std::optional<Reference> observable_reference(const std::string& name, const ReferencePoint& p) {
  const int d = p.dim;
  if (auto j = cutoff_index(name)) {
    auto base = observable_reference(name.substr(0, name.size() - obs::cutoff_suffix(*j).size()), p);
    if (base)
      base->basis += "; 1/|v12.n| regularised below " +
                     six_digits(obs::kNormalSpeedCutoffs[static_cast<std::size_t>(*j)]) + " v_E";
    return base;
  }
  const double a2 = th::a2_sonine(p.alpha, d);
  const double chi = th::chi_E(p.phi, d);
  const double alpha = p.alpha;
  const bool driven = p.driven;
  const char* mc = "molecular chaos";
  const char* enskog = "Enskog";
  const char* exact = "exact steady state";
  // Driven-only references: T_E, omega_E(T_E) and the injected power exist only with noise.
  if (driven) {
    if (name == "T_over_TE") return reference_of(1.0, enskog, "T_E", eqs({"eq:T-Ensk"}), "T = T_E");
    if (name == "omega_over_omegaE")
      return reference_of(1.0, enskog, "T_E", eqs({"omega-Ensk"}), "omega = omega_E(T_E) = chi_E omega0(T_E)");
    if (name == "energy_balance")
      return reference_of(1.0, exact, "any", eqs({"eq:gammadef", "B33"}), "collisional loss = injected power");
    if (name == "Gamma_over_GammaE")
      return reference_of(p.injection_factor, exact, "any", eqs({"B33"}),
                  "Gamma(T) = Gamma_E(T_E), times the injection factor " + six_digits(p.injection_factor));
    if (name == "Gamma")
      return reference_of(p.injection_factor * p.xi0_squared, exact, "any", eqs({"eq:gammadef"}),
                  "Gamma = m xi0^2, times the injection factor " + six_digits(p.injection_factor));
    if (name == "Gamma_over_GammaE_T" && p.measured_T_over_TE && *p.measured_T_over_TE > 0.0)
      return reference_of(p.injection_factor * std::pow(*p.measured_T_over_TE, -1.5), exact, "measured T",
                  eqs({"eq:ratio-gamma"}), "Gamma(T)/Gamma_E(T) = (T_E/T)^{3/2}, times the injection factor");
    if (name == "p_over_pE")
      return reference_of(1.0, enskog, "T_E", eqs({"eq:pressmc", "eq:T-Ensk"}), "p = p_E(T_E)");
    if (name == "pex_over_pexE") return reference_of(1.0, enskog, "T_E", eqs({"B22"}), "B_22 = 1");
    for (int j = 0; j < obs::kCutoffs; ++j) {
      const double x = obs::kNormalSpeedCutoffs[static_cast<std::size_t>(j)];
      if (name == std::string("frac_gn_below_") + obs::kCutoffLabels[static_cast<std::size_t>(j)])
        return reference_of(th::fraction_normal_speed_below(x), enskog, "T_E", eqs({"eq:collav"}),
                    "P(|v12.n| < x_c v_E) = 1 - exp(-x_c^2/2), the flux-weighted normal component");
    }
    if (name == "B_3_3")
      return reference_of(p.injection_factor, exact, "any", eqs({"B33"}),
                  "B_33 = Gamma(T)/Gamma_E(T_E) = 1, times the injection factor (1 - 1/N with the mean kick removed)");
  }
  if (name == "omega_over_omegaE_T")
    return reference_of(1.0, enskog, "measured T", eqs({"eq:omega-Ensk"}), "omega = omega_E(T) = chi_E omega0(T)");
  if (name == "Z")
    return reference_of(th::Z_E(alpha, p.phi, d), enskog, "any", eqs({"eq:pressmc"}),
                "p_E/(nT) = 1 + 2^{d-2}(1 + alpha) chi_E phi");
  if (name == "a2")
    return reference_of(a2, "first Sonine approximation", "any", eqs({"eq:a2"}),
                "a2 = 16(1 - alpha)(1 - 2 alpha^2)/(73 + 56d - 24 alpha d - 105 alpha + 30(1 - alpha) alpha^2)");
  if (name == "g2_coll")
    return reference_of(th::coll_g_squared(a2, d), mc, "any", eqs({"eq:averages", "eq:a2"}), "<g^2> = (d+1)(1 + a2/4)");
  if (name == "G2_coll")
    return reference_of(th::coll_G_squared(a2, d), mc, "any", eqs({"eq:averages", "eq:a2"}), "<G^2> = d/4 + (d+2) a2/16");
  if (name == "gstar2_coll")
    return reference_of(th::coll_gstar_squared(alpha, a2, d), mc, "any", eqs({"eq:averages", "eq:a2"}),
                "<g*^2> = <g^2> - 2(1 - alpha^2)(1 + a2/4) (the paper drops the 2)");
  if (name == "gn2_coll")
    return reference_of(th::coll_gn_squared(a2, d), mc, "any", eqs({"eq:averages", "eq:a2"}), "<(g.n)^2> = 2(1 + a2/4)");
  if (name == "c1sq_coll")
    return reference_of(th::coll_c1_squared(a2, d), mc, "any", eqs({"eq:averages", "eq:a2"}),
                "<c1^2> = (2d+1)/4 + (2d+3) a2/16");
  if (name == "c1c2_coll")
    return reference_of(th::coll_c1_dot_c2(a2, d), mc, "any", eqs({"eq:averages", "eq:a2"}), "<c1.c2> = -(1/4)(1 - a2/4)");
  if (name == "c1starc2star_coll")
    return reference_of(th::coll_c1star_dot_c2star(alpha, a2, d), mc, "any", eqs({"eq:averages", "eq:a2"}),
                "<c1*.c2*> = <c1.c2> + (1/2)(1 - alpha^2)(1 + a2/4)");
  if (name == "cos_psi12_coll")
    return reference_of(th::coll_cos_psi12(d), mc, "any", eqs({"eq:averages"}), "Maxwellian f, by quadrature");
  if (name == "psi12_deg_coll")
    return reference_of(th::coll_psi12_degrees(d), mc, "any", eqs({"eq:averages"}), "Maxwellian f, by quadrature");
  if (name == "b_coll")
    return reference_of(th::coll_impact_parameter(d), mc, "any", eqs({"b33"}), "P(b) = (d-1) b^{d-2}, <b> = (d-1)/d");
  if (name == "sqrt1mb2_coll")
    return reference_of(th::coll_abs_cos_theta(d), mc, "any", eqs({"b33"}),
                "<|cos theta|> = Gamma(3/2) Gamma((d+1)/2)/Gamma((d+2)/2)");
  if (name == "c1c2_over_g_coll")
    return reference_of(0.0, mc, "any", eqs({"a19"}), "exactly 0 for any isotropic f");
  if (name == "c1c2_over_gcos_coll")
    return reference_of(0.0, mc, "any", eqs({"a20"}), "exactly 0 for any isotropic f");
  if (name == "Y") return reference_of(chi, "elastic hard spheres", "any", eqs({"eq:vlcs"}), "chi_E at the same phi");
  if (name == "Y_minus" || name == "Y_plus") return reference_of(chi, enskog, "any", eqs({"eq:vlcs"}), "chi_E");
  if (name == "chi_minus")
    return reference_of(chi, enskog, "any", eqs({"B00", "eq:vlcs"}), "chi(-) = chi_E B_00 with B_00 = 1");
  if (name == "c1c2_contact") return reference_of(0.0, mc, "any", eqs({"a21"}), "no velocity correlations");
  if (name == "c1c2_dyn_minus")
    return reference_of(0.0, enskog, "T_E", eqs({"a23"}), "(d/4)[1 - (T_E/T) B20/B00] with B = 1, T = T_E");
  if (name == "c1c2_dyn")
    return reference_of(0.25 * (1.0 - alpha), enskog, "T_E", eqs({"a22"}), "(1 - alpha)/4 (all B = 1, T = T_E)");
  if (name.rfind("n_contact_1em", 0) == 0 && name.size() == 14 && name[13] >= '1' && name[13] <= '6') {
    const double delta = std::pow(10.0, -(name[13] - '0'));
    const double shell = th::omega_d(d) / d * (std::pow(1.0 + delta, d) - 1.0);
    return reference_of(th::number_density(p.phi, d) * chi * shell, "elastic hard spheres", "any", eqs({"eq:vlcs", "eq:g-unc"}),
                "n(delta) = n chi_E (Omega_d/d)((1 + delta)^d - 1), g = chi_E in the shell");
  }
  int n = 0, m = 0;
  if (moment_indices(name, 'B', n, m) || moment_indices(name, 'b', n, m))
    return reference_of(1.0, enskog, name[0] == 'B' ? "T_E" : "measured T", eqs({"a4", "a25"}), "M_nm = M^E_nm");
  return std::nullopt;
}

std::optional<MomentPrediction> moment_prediction(const std::string& name, const ReferencePoint& p,
                                                  const std::map<std::string, double>& means,
                                                  const std::map<std::string, double>& stderrs) {
  const int d = p.dim;
  const auto t = mean_of(means, "T_over_TE");
  if (!t) return std::nullopt;
  auto B = [&](int n, int m) { return mean_of(means, "B_" + std::to_string(n) + "_" + std::to_string(m)); };
  auto done = [](double v, std::vector<PaperEquation> e, double se = 0.0) {
    return MomentPrediction{v, se, std::move(e)};
  };
  if (name == "c1c2_coll" || name == "c1sq_coll") {
    const auto b11 = B(1, 1), b31 = B(3, 1);
    if (!b11 || !b31) return std::nullopt;
    if (name == "c1c2_coll") return done(th::coll_c1_dot_c2_from_B(*b11, *b31, *t, d), eqs({"a16", "a24"}));
    return done(th::coll_c1_squared_from_B(*b11, *b31, *t, d), eqs({"a18", "a24"}));
  }
  if (name == "c1c2_over_g_coll") {
    const auto b01 = B(0, 1), b11 = B(1, 1), b21 = B(2, 1);
    if (!b01 || !b11 || !b21) return std::nullopt;
    return done(th::coll_c1_dot_c2_over_g_from_B(*b01, *b11, *b21, *t, d), eqs({"a19"}));
  }
  if (name == "c1c2_over_gcos_coll") {
    const auto b00 = B(0, 0), b11 = B(1, 1), b20 = B(2, 0);
    if (!b00 || !b11 || !b20) return std::nullopt;
    return done(th::coll_c1_dot_c2_over_abs_gn_from_B(*b00, *b11, *b20, *t, d), eqs({"a20"}));
  }
  if (name == "c1c2_dyn" || name == "c1c2_dyn_minus") {
    const auto b00 = B(0, 0), b20 = B(2, 0), b22 = B(2, 2);
    if (!b00 || !b20 || (name == "c1c2_dyn" && !b22)) return std::nullopt;
    if (name == "c1c2_dyn_minus") return done(th::c1_dot_c2_dyn_precollision_from_B(*b00, *b20, *t, d), eqs({"a23"}));
    return done(th::c1_dot_c2_dyn_from_B(*b00, *b20, *b22, *t, p.alpha, d), eqs({"a22"}));
  }
  if (name == "Z") {
    const auto b22 = B(2, 2);
    if (!b22) return std::nullopt;
    const auto se = mean_of(stderrs, "B_2_2");
    return done(th::Z_from_B22(*b22, *t, p.alpha, p.phi, d), eqs({"B22"}),
                se ? (th::Z_E(p.alpha, p.phi, d) - 1.0) * *se / *t : 0.0);
  }
  return std::nullopt;
}

const std::vector<TheoryHistogram>& theory_histograms() {
  // The ranges the observers bin on (observables/collisional.hpp, velocity.hpp, moments.hpp).
  static const std::vector<TheoryHistogram> list{
      {"P_g", 0.0, 6.0, true},          {"P_G", 0.0, 3.0, true},     {"P_v", 0.0, 5.0, false},
      {"P_b", 0.0, 1.0, false},         {"P_cos_psi12", -1.0, 1.0, false}, {"P_c1c2", -3.0, 3.0, false},
      {"f_c", 0.0, 8.0, true},          {"P_log10_gn", -7.0, 1.0, false},
      {"P_log10_g", -7.0, 1.0, false},
  };
  return list;
}

namespace {

struct DensityDef {
  std::string basis;
  std::vector<PaperEquation> equations;
};

// The density of histogram `name` as a function, with a2 given; nullopt for histograms without one.
std::optional<std::pair<std::function<double(double)>, DensityDef>> density_of(const std::string& name, double a2,
                                                                             int d) {
  using F = std::function<double(double)>;
  const std::string sonine = "first order in a2";
  if (name == "P_g")
    return std::pair{F([=](double g) { return th::P_relative_speed(g, a2, d); }),
                     DensityDef{"molecular chaos, Sonine f: P_r(g), " + sonine, eqs({"b1", "eq:a2"})}};
  if (name == "P_G")
    return std::pair{F([=](double G) { return th::P_cm_speed(G, a2, d); }),
                     DensityDef{"molecular chaos, Sonine f: P_CM(G), " + sonine, eqs({"eq:b2", "eq:a2"})}};
  if (name == "f_c")
    return std::pair{F([=](double c) { return th::P_speed(c, a2, d); }),
                     DensityDef{"Sonine f: Omega_d c^{d-1} phi(c)[1 + a2 S2(c^2)], " + sonine,
                                eqs({"eq:expansion", "eq:a2"})}};
  if (name == "P_v")
    return std::pair{F([=](double v) { return th::P_colliding_speed(v, d); }),
                     DensityDef{"molecular chaos, Maxwellian f: P(v) of a colliding particle", eqs({"eq:Pc_1"})}};
  if (name == "P_b")
    return std::pair{F([=](double b) { return th::P_impact_parameter(b, d); }),
                     DensityDef{"molecular chaos, any f: (d-1) b^{d-2}", eqs({"b33", "b3"})}};
  if (name == "P_cos_psi12")
    return std::pair{F([=](double x) { return th::P_cos_psi12(x, d); }),
                     DensityDef{"molecular chaos, Maxwellian f, by quadrature (docs/theory.md)",
                                eqs({"eq:collav", "eq:mc"})}};
  if (name == "P_c1c2")
    return std::pair{F([=](double y) { return th::P_c1_dot_c2(y, d); }),
                     DensityDef{"molecular chaos, Maxwellian f, closed form (docs/theory.md)",
                                eqs({"eq:collav", "eq:mc"})}};
  if (name == "P_log10_gn")
    return std::pair{F([](double y) { return th::P_log10_normal_speed(y); }),
                     DensityDef{"Enskog at T = T_E: ln(10) x^2 exp(-x^2/2), x = |v12.n|/v_E",
                                eqs({"eq:collav", "eq:T-Ensk"})}};
  if (name == "P_log10_g")
    return std::pair{F([=](double y) { return th::P_log10_relative_speed(y, d); }),
                     DensityDef{"Enskog at T = T_E: ln(10) u^(d+1) exp(-u^2/2) / c_d, u = v12/v_E, "
                                "c_d = 2^((d-1)/2) Gamma((d+1)/2)",
                                eqs({"eq:collav", "eq:T-Ensk"})}};
  return std::nullopt;
}

}  // namespace

std::optional<TheoryDensity> histogram_theory_density(const std::string& name, const std::vector<double>& edges,
                                                      double a2, int dim) {
  auto def = density_of(name, a2, dim);
  if (!def) return std::nullopt;
  TheoryDensity out;
  out.basis = def->second.basis;
  out.equations = def->second.equations;
  for (std::size_t k = 0; k + 1 < edges.size(); ++k) out.density.push_back(bin_average(def->first, edges[k], edges[k + 1]));
  return out;
}

std::optional<std::vector<double>> histogram_theory_curve(const std::string& name, const std::vector<double>& x,
                                                          double a2, int dim) {
  auto def = density_of(name, a2, dim);
  if (!def) return std::nullopt;
  std::vector<double> out;
  out.reserve(x.size());
  for (double v : x) out.push_back(def->first(v));
  return out;
}

}  // namespace kickgas
