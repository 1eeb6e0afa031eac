// ResolvedScenario: the spec's YAML with the gain rule's choices noted.
#include "worlds/sim/resolved.h"

namespace raven::worlds {
namespace {

std::string Exact(double v) { return ShortestNumber(v); }

// What vehicle i's adaptive gains are, in comment lines (none for hover_pd
// and the baseline, which adapt nothing).
std::vector<std::string> GainNotes(const Simulation& sim, int i) {
  const vehicles::InnerLoopModel* m = sim.inner_model(i);
  if (!m || m->config.law == "baseline") return {};
  const vehicles::InnerLoopConfig& c = m->config;
  if (c.gamma.size()) return {"adaptive gains: the gamma given (gain rule not used)"};
  if (!c.gain_rule) return {"adaptive gains: (3.23) x gain_scale " + Exact(c.gain_scale) + " (gain rule off)"};
  std::vector<std::string> notes;
  notes.push_back("gain rule chose fraction " + Exact(m->gain_fraction) + " of the (3.23) gains, x gain_scale " +
                  Exact(c.gain_scale) + " = " + Exact(m->gain_fraction * c.gain_scale));
  std::string tested = "  stable at a true delay of " + Exact(m->gain_test_delay_s) + " s without a failure";
  if (m->gain_test_lambda < 1) tested += ", rotor 1 at lambda " + Exact(m->gain_test_lambda);
  if (m->gain_test_collective < 1) tested += ", every rotor at lambda " + Exact(m->gain_test_collective);
  if (m->gain_test_v_step > 0) tested += ", a command velocity step of " + Exact(m->gain_test_v_step) + " m/s";
  notes.push_back(tested);
  if (!m->gain_rule_why.empty()) notes.push_back("  the next larger fraction refused: " + m->gain_rule_why);
  return notes;
}

}  // namespace

std::string ResolvedScenario(const Simulation& sim) {
  const WorldSpec& w = sim.spec();
  std::vector<std::vector<std::string>> notes;
  for (int i = 0; i < static_cast<int>(w.vehicles.size()); ++i) notes.push_back(GainNotes(sim, i));
  return ResolvedScenarioYaml(w, notes);
}

}  // namespace raven::worlds
