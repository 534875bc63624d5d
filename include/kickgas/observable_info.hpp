#pragma once
// What every series and histogram kickgas writes means, and what kinetic theory predicts for it:
// one table (src/observable_info.cpp) behind the attributes of the result file's observables and
// histograms (docs/output-format.md), the `kickgas theory` command and, through those two, the
// figures (analysis/). Equations are the paper's: Pagonabarraga, Trizac, van Noije & Ernst, Phys.
// Rev. E 65, 011303 (2002), by LaTeX \label and by the number its source gives them
// (docs/theory.md, "Equation numbers"). The formulas are those of include/kickgas/theory.hpp.
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace kickgas {

// A paper equation: its LaTeX label as in the source ("eq:T-Ensk", "a16") and its number ("17",
// "A.4").
struct PaperEquation {
  std::string label;
  std::string number;
};

// The paper's equation of a LaTeX label; throws std::invalid_argument for a label the table of
// docs/theory.md does not have.
PaperEquation paper_equation(const std::string& label);

struct ObservableInfo {
  std::string description;
  std::string units;                     // "1" for a pure number; sigma = m = T_E = 1
  std::vector<PaperEquation> equations;  // what the statistic estimates; may be empty
};

// The entry of a series or histogram name (exact names and the families B_n_m, b_n_m,
// NAME_cut0p1 ..., frac_gn_below_..., n_contact_1emM); nullopt for a name kickgas does not write.
std::optional<ObservableInfo> observable_info(const std::string& name);

// Every name with an entry: the exact names and the families expanded (B_n_m, b_n_m for n, m = 0..4,
// the cutoff scans, frac_gn_below_..., n_contact_1emM), series and histograms, sorted.
std::vector<std::string> observable_names();

// "eq:a", "b" and "(1), (2)": the labels and numbers of a list, joined by ", ".
std::string equation_labels(const std::vector<PaperEquation>& equations);
std::string equation_numbers(const std::vector<PaperEquation>& equations);

// Where a point sits: what a reference value depends on besides the statistic's name.
struct ReferencePoint {
  double alpha = 1.0;
  double phi = 0.0;
  int dim = 2;
  bool driven = false;            // alpha < 1 with noise; at alpha = 1 nothing has a T_E
  double xi0_squared = 0.0;       // the noise strength (driven points)
  double injection_factor = 1.0;  // injected power over N (d/2) m xi0^2: 1 - 1/N with the mean kick removed
  std::optional<double> measured_T_over_TE;  // for the references taken at the measured temperature
};

// The kinetic-theory value of a statistic, and what it rests on.
struct Reference {
  double value = 0.0;
  std::string kind;         // "Enskog", "molecular chaos", "exact steady state", "elastic hard spheres"
  std::string temperature;  // "T_E", "measured T", or "any" (a reduced quantity independent of T)
  std::vector<PaperEquation> equations;
  std::string basis;  // one sentence: the approximation, the formula and the equation
};

// nullopt where no theory value exists (machine figures, contact-fit systematics, R0, R1, ...).
// Enskog: molecular chaos with chi = chi_E at T = T_E; the collisional averages carry a2 from eq.
// a2 to first order; B_nm = b_nm = 1; exact steady-state identities carry the injection factor.
std::optional<Reference> observable_reference(const std::string& name, const ReferencePoint& point);

// Predictions from the point's own measured B_n_m and T/T_E (the Appendix relations), for the
// statistics that have one: c1c2_coll, c1sq_coll (eqs. a16, a18), c1c2_over_g_coll (a19),
// c1c2_over_gcos_coll (a20, corrected), c1c2_dyn (a22), c1c2_dyn_minus (a23) and Z (through B_2_2,
// eq. B22 corrected). `means` maps series names to their means; nullopt when an input is missing.
struct MomentPrediction {
  double value = 0.0;
  double stderr_of_mean = 0.0;  // propagated from the one input it is linear in (Z: B_2_2), else 0
  std::vector<PaperEquation> equations;
};
std::optional<MomentPrediction> moment_prediction(const std::string& name, const ReferencePoint& point,
                                                  const std::map<std::string, double>& means,
                                                  const std::map<std::string, double>& stderrs = {});

// The molecular-chaos (or Enskog) probability density of a histogram's variable, averaged over each
// bin [edges[k], edges[k+1]) (so it compares with counts/(total width)), for the Sonine coefficient a2
// (the result file uses eq. a2 at the point's alpha; 0 is the Maxwellian; distributions that do not
// depend on it ignore it); nullopt for histograms without one.
struct TheoryDensity {
  std::vector<double> density;  // one per bin
  std::string basis;
  std::vector<PaperEquation> equations;
};
std::optional<TheoryDensity> histogram_theory_density(const std::string& name, const std::vector<double>& edges,
                                                      double a2, int dim);
// The same density at points x (for smooth curves); nullopt as above.
std::optional<std::vector<double>> histogram_theory_curve(const std::string& name, const std::vector<double>& x,
                                                          double a2, int dim);
// The histograms that have a theory density, with the range kickgas bins them on.
struct TheoryHistogram {
  std::string name;
  double lo, hi;
  bool depends_on_a2;
};
const std::vector<TheoryHistogram>& theory_histograms();

}  // namespace kickgas
