#include "worlds/experiments/analysis.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>
#include <stdexcept>

#include "engine/format.h"
#include "engine/log.h"
#include "controllers/analysis.h"
#include "worlds/experiments/data_paths.h"
#include "worlds/experiments/command_error.h"
#include "worlds/scenario/scenario.h"
#include "worlds/sim/simulation.h"
#include "worlds/experiments/f16/f16.h"
#include "worlds/experiments/f16/f16_margin.h"

#include "render/gnuplot.h"

namespace raven::worlds {
namespace rc = raven::control;
namespace fs = std::filesystem;

namespace {

// A user error: printed as `raven: error: --field: what`, exit code 2.
struct UsageError : std::runtime_error {
  UsageError(const std::string& field, const std::string& what) : std::runtime_error(field + ": " + what) {}
};

std::string Num(double v, int prec = 4) { return engine::Significant(v, prec); }
std::string Ms(double s) { return std::isfinite(s) ? Num(1000.0 * s, 4) : "inf"; }

void RunGnuplot(const fs::path& script) { render::RunGnuplotScript("gnuplot", script.string()); }

// A path in a gnuplot script: refused if it holds a control character, quoted.
std::string GpPath(const fs::path& p) {
  render::CheckPlainPath(p.string());
  return render::GnuplotString(p.string());
}

std::string Lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

bool IsF16(const std::string& target) { return Lower(target) == "f16"; }

// Wraps a command body: usage errors and bad input are one line and exit code 2.
template <class F>
void Guarded(F&& body) {
  int code = 0;
  try {
    code = body();
  } catch (const UsageError& e) {
    std::fprintf(stderr, "raven: error: %s\n", e.what());
    code = 2;
  } catch (const ScenarioError& e) {
    std::fprintf(stderr, "%s\n", e.what());
    code = 2;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "raven: error: %s\n", e.what());
    code = 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "raven: error: %s\n", e.what());
    code = 1;
  }
  if (code != 0) throw CommandFailed(code);
}

void PrintProbes(std::ostream& os, const rc::CriticalDelay& c) {
  os << "probes (true delay -> verdict):";
  for (const auto& p : c.probes) os << " " << Ms(p.tau) << (p.unstable ? "U" : "s");
  os << " (ms; U unstable, s stable)\n";
}

// ------------------------------------------------------------------ margin

std::vector<double> ParseList(const std::string& field, const std::string& s) {
  std::vector<double> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      const double v = std::stod(item, &used);
      if (used != item.size() || !(v > 0) || !std::isfinite(v)) throw std::invalid_argument("");
      out.push_back(v);
    } catch (const std::exception&) {
      throw UsageError(field, "expected a comma-separated list of numbers > 0, got '" + s + "'");
    }
  }
  if (out.empty()) throw UsageError(field, "give at least one value");
  return out;
}

void CheckBounds(const MarginArgs& a) {
  if (!std::isnan(a.omega_bound) && !(a.omega_bound >= 0 && std::isfinite(a.omega_bound)))
    throw UsageError("--omega-bound", "must be >= 0, got " + Num(a.omega_bound));
  if (!std::isnan(a.omega_f_bound) && !(a.omega_f_bound >= 0 && std::isfinite(a.omega_f_bound)))
    throw UsageError("--omega-f-bound", "must be >= 0, got " + Num(a.omega_f_bound));
  if (!(a.omega_margin >= 1)) throw UsageError("--omega-margin", "must be >= 1, got " + Num(a.omega_margin));
  if (!(a.tolerance > 0)) throw UsageError("--tolerance", "must be > 0 s, got " + Num(a.tolerance));
  if (!(a.tau_goal > 0)) throw UsageError("--tau-goal", "must be > 0 s, got " + Num(a.tau_goal));
}

std::string TunedPathFor(const MarginArgs& a, double delay) {
  if (!a.tuned.empty()) return a.tuned;
  char buf[32];
  std::snprintf(buf, sizeof buf, "tau%03ld.json", std::lround(delay * 1000.0));
  return F16TunedDir() + "/" + buf;
}

f16::MarginOptions F16Options(const MarginArgs& a) {
  f16::MarginOptions o;
  o.design_delay = a.design_delay < 0 ? 0.08 : a.design_delay;
  o.tolerance = a.tolerance;
  o.max_delay = a.max_delay;
  try {
    rc::DelaySteps(o.design_delay, o.dT, "design delay");
  } catch (const std::invalid_argument& e) {
    throw UsageError("--design-delay", e.what());
  }
  if (!(o.max_delay > o.design_delay))
    throw UsageError("--max-delay", "must be > the design delay " + Num(o.design_delay) + " s");
  return o;
}

// The tuned parameters of the file, or a usage error naming --tuned.
f16::TunedSet ReadTunedOrUsage(const std::string& path) {
  try {
    return f16::ReadTuned(path);
  } catch (const std::exception& e) {
    throw UsageError("--tuned", e.what());
  }
}

// The F-16 law under test: LQR* (no free parameters) or a law with its
// tuned parameters; `source` says where they came from.
struct F16Law {
  rc::AdaptiveConfig cfg;
  bool star = false;
  std::string source = "no free parameters";
};

F16Law ResolveF16Law(const MarginArgs& a, const f16::Benchmark& bench, const f16::MarginOptions& opt) {
  f16::BenchmarkOptions bo;
  bo.delay = opt.design_delay;
  const std::string law_name = Lower(a.controller);
  F16Law l;
  l.star = law_name == "lqr*" || law_name == "lqrstar";
  if (l.star) {
    l.cfg = rc::Table41Config(rc::Law::Baseline);
    l.cfg.name = "LQR*";
    return l;
  }
  rc::Law law;
  try {
    law = rc::LawFromName(a.controller);
  } catch (const std::invalid_argument& e) {
    throw UsageError("--controller", std::string(e.what()) + " or lqrstar");
  }
  std::map<std::string, double> params;
  if (!f16::FreeParameters(law).empty()) {
    const std::string path = TunedPathFor(a, opt.design_delay);
    const f16::TunedSet set = ReadTunedOrUsage(path);
    auto it = set.find(rc::LawName(law));
    if (it == set.end()) throw UsageError("--tuned", path + " has no " + rc::LawName(law) + " entry");
    params = it->second;
    l.source = path;
  }
  l.cfg = f16::MakeConfig(law, params, bench, bo);
  return l;
}

// What the F-16 margin run does, as the report's opening lines.
void WriteF16MarginHeader(std::ostream& rep, const F16Law& l, const f16::MarginOptions& opt) {
  rep << "# Critical delay: F-16 (4.75)-(4.77), controller " << l.cfg.name << "\n\n"
      << "- controller designed for tau = " << Ms(opt.design_delay) << " ms, dT = " << opt.dT
      << " s; parameters: " << l.source << "\n"
      << "- true input delay increased with the controller unchanged (4.2.4); the integrator (4.78) keeps r(t - "
      << Ms(opt.design_delay) << " ms)\n"
      << "- run: alpha_command() for 40 s then zero command to " << opt.duration << " s\n"
      << "- unstable: |alpha - alpha_m| > " << opt.criterion.bound << " rad, or max |alpha - alpha_m| over the last "
      << opt.criterion.window_s << " s >= " << opt.criterion.growth << " x that over the " << opt.criterion.window_s
      << " s before (and > " << opt.criterion.floor << " rad); the rule against the first window is off\n"
      << "- bisection tolerance " << Ms(opt.tolerance) << " ms, search up to " << Ms(opt.max_delay) << " ms\n\n";
}

// tau_crit (or why it was not found) and the probes of the bisection.
void ReportCriticalDelay(std::ostream& rep, const rc::CriticalDelay& crit) {
  if (crit.found)
    rep << "\n**tau_crit = " << Ms(crit.tau_crit) << " ms** (stable at " << Ms(crit.lo) << " ms, unstable at "
        << Ms(crit.hi) << " ms)\n\n";
  else
    rep << "\ntau_crit not found: " << crit.note << "\n\n";
  PrintProbes(rep, crit);
}

// The margins from theory: Nyquist for a fixed linear loop, (4.74) for BGF.
void ReportTheoryMargins(std::ostream& rep, const MarginArgs& a, const f16::Benchmark& bench, const F16Law& l,
                         const Eigen::MatrixXd& K_x, const f16::MarginRun& nominal, const f16::MarginOptions& opt) {
  const rc::AdaptiveConfig& cfg = l.cfg;
  if (!cfg.features.direct && !cfg.features.indirect) {  // a fixed linear loop: its Nyquist delay margin
    const Eigen::MatrixXd B_true = bench.nominal.B * bench.truth.Lambda;
    const Eigen::MatrixXd A_true = bench.nominal.A + B_true * bench.truth.K_pert;
    rep << "\nfixed linear loop: continuous-time delay margin PM/w_c (Nyquist of -K_x (sI - A)^-1 B on the true "
           "plant) = "
        << Ms(rc::LtiDelayMargin(A_true, B_true, K_x)) << " ms; the sampled loop (ZOH, dT = " << opt.dT
        << " s) loses about dT/2\n";
  }
  if (cfg.features.bgf) {
    const double wb = a.omega_bound >= 0 ? a.omega_bound : a.omega_margin * nominal.omega_max;
    const double wfb = a.omega_f_bound >= 0 ? a.omega_f_bound : a.omega_margin * nominal.omega_f_max;
    const rc::AdaptiveModel M = f16::CompileAt(bench, cfg, opt.design_delay, opt.dT);
    const rc::TheoryMargin t = rc::ComputeTheoryMargin(rc::TheoryInput(cfg, M, wb, wfb));
    rep << "\ntheory margin (4.74) with ||omega|| <= " << Num(wb) << ", ||omega_f|| <= " << Num(wfb)
        << (a.omega_bound >= 0 ? " (stated)" : " (measured x " + Num(a.omega_margin) + ")")
        << ", gamma_0 = " << Num(cfg.forgetting.gamma_0) << ", gamma_c = " << Num(cfg.gains.gamma_c)
        << ": tau_i = " << Ms(t.tau_i) << " ms, tau_ii = " << Ms(t.tau_ii) << " ms, **tau* = " << Ms(t.tau_star)
        << " ms** (condition " << (t.binding == 1 ? "i" : "ii") << " binds)\n";
  } else {
    rep << "\ntheory margin: (4.74) is the TDR law's (it needs the bound gamma_0 of BGF); not computed for " << cfg.name
        << "\n";
  }
}

// Prints the report and writes it as margin.md, with the probes as probes.csv.
void WriteMarginReport(const fs::path& out, const std::string& rep, const rc::CriticalDelay& crit) {
  std::cout << rep;
  engine::WriteTextAtomic((out / "margin.md").string(), rep);
  std::ostringstream csv;
  csv << "true_delay_s,unstable\n";
  for (const auto& p : crit.probes) csv << p.tau << ',' << (p.unstable ? 1 : 0) << '\n';
  engine::WriteTextAtomic((out / "probes.csv").string(), csv.str());
  std::cout << "wrote " << (out / "margin.md").string() << " and probes.csv\n";
}

int MarginF16(const MarginArgs& a) {
  const f16::MarginOptions opt = F16Options(a);
  const f16::Benchmark bench = f16::MakeBenchmark(opt.design_delay);
  const F16Law l = ResolveF16Law(a, bench, opt);
  const Eigen::MatrixXd K_x = l.star ? bench.lqr_star.K_x : bench.lqr.K_x;
  const fs::path out = a.out.empty() ? fs::path("out/margin_f16_" + Lower(a.controller)) : fs::path(a.out);
  if (const std::string bad = engine::MakeOutputFolder(out.string()); !bad.empty())
    throw std::invalid_argument("--out: " + bad);
  std::ostringstream rep;
  WriteF16MarginHeader(rep, l, opt);
  const f16::MarginRun nominal = f16::RunTrueDelay(bench, l.cfg, K_x, opt.design_delay, opt, l.star);
  rep << "nominal run at the design delay: " << nominal.verdict.reason << "; max ||omega|| = " << Num(nominal.omega_max)
      << ", max ||omega_f|| = " << Num(nominal.omega_f_max) << "\n";
  const f16::MarginRun at_zero = f16::RunTrueDelay(bench, l.cfg, K_x, 0.0, opt, l.star);
  rep << "run at true delay 0 (controller still built for " << Ms(opt.design_delay)
      << " ms): " << (at_zero.verdict.unstable ? "unstable" : "stable") << ", " << at_zero.verdict.reason << "\n";
  const rc::CriticalDelay crit = f16::CriticalDelayOf(bench, l.cfg, K_x, opt, l.star);
  ReportCriticalDelay(rep, crit);
  ReportTheoryMargins(rep, a, bench, l, K_x, nominal, opt);
  WriteMarginReport(out, rep.str(), crit);
  return 0;
}

// ------------------------------------------------------- margin candidates

// The omega bounds of the candidates: stated, or measured on the tuned TDR at
// the design delay times a margin.
struct OmegaBounds {
  double wb = 0, wfb = 0;
  f16::MarginRun nominal;
};

OmegaBounds CandidateBounds(const MarginArgs& a, const f16::Benchmark& bench, const f16::BenchmarkOptions& bo,
                            const std::map<std::string, double>& start, const f16::MarginOptions& opt) {
  OmegaBounds o;
  const rc::AdaptiveConfig tuned = f16::MakeConfig(rc::Law::TDR, start, bench, bo);
  o.nominal = f16::RunTrueDelay(bench, tuned, bench.lqr.K_x, opt.design_delay, opt);
  o.wb = a.omega_bound >= 0 ? a.omega_bound : a.omega_margin * o.nominal.omega_max;
  o.wfb = a.omega_f_bound >= 0 ? a.omega_f_bound : a.omega_margin * o.nominal.omega_f_max;
  return o;
}

// What the candidates study does, as the report's opening lines.
std::string CandidatesHeader(const MarginArgs& a, const f16::MarginOptions& opt, const std::string& path,
                             const OmegaBounds& w) {
  std::ostringstream head;
  head << "# TDR candidates designed for tau_design (thesis 4.2.4, figs. 4-13, 4-14)\n\n"
       << "- F-16 (4.75)-(4.77), design delay " << Ms(opt.design_delay) << " ms, dT " << opt.dT << " s\n"
       << "- omega bounds: ||omega|| <= " << Num(w.wb) << ", ||omega_f|| <= " << Num(w.wfb)
       << (a.omega_bound >= 0 ? " (stated)"
                              : " (measured on the tuned TDR of " + path + ": " + Num(w.nominal.omega_max) + ", " +
                                    Num(w.nominal.omega_f_max) + ", times " + Num(a.omega_margin) + ")")
       << (a.budget > 0 ? "\n- each candidate: J (4.79) minimised at the design delay by NLopt LN_BOBYQA (" +
                              std::to_string(a.budget) + " runs from the tuned TDR)"
                        : std::string("\n- each candidate: the tuned TDR as is (--budget 0)"))
       << " with Gamma(0) and gamma_0 scaled down so that tau* (4.74) >= tau_design\n"
       << "- tau_crit: true delay increased by bisection (tolerance " << Ms(opt.tolerance)
       << " ms), controller unchanged; unstable: |alpha - alpha_m| > " << opt.criterion.bound
       << " rad or a non-decaying envelope over the last " << opt.criterion.window_s << " s of " << opt.duration
       << " s\n"
       << "- J2 (4.81) with tau_bar = tau* / tau_goal, tau_goal = " << Ms(a.tau_goal) << " ms\n\n";
  return head.str();
}

// The candidates' table (Markdown), rows (CSV), plot data and tuned files.
struct CandidateTables {
  std::ostringstream md, csv, dat;  // written (write-then-rename) when complete
};

void StartCandidateTables(CandidateTables& t) {
  t.md
      << "| # | tau_design (ms) | gamma_0 | gamma_c | tau* theory (ms) | tau_crit sim (ms) | bracket (ms) | J (4.79) | "
         "J2 (4.81) | max omega | max omega_f | bounds held | nominal verdict |\n"
      << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  t.csv << "candidate,tau_design_s,gamma_0,gamma_c,tau_star_s,tau_i_s,tau_ii_s,tau_crit_s,tau_crit_lo_s,tau_crit_hi_s,"
           "J,J2,e_bar,u_bar,du_bar,omega_max,omega_f_max,omega_bound,omega_f_bound,bounds_held,evaluations\n";
  t.dat << "# i tau_design_ms tau_star_ms tau_crit_ms J2 J\n";
}

// Candidate i's row in each table, and its tuned-parameter file.
void AddCandidate(CandidateTables& t, const fs::path& out, int i, double dms, const f16::Candidate& c,
                  const MarginArgs& a, const OmegaBounds& w, const f16::BenchmarkOptions& bo) {
  const double td = dms / 1000.0;
  const double j2 = std::isfinite(c.J)
                        ? rc::CostJ2(c.normalised.e, c.normalised.u, c.normalised.du, c.theory.tau_star, a.tau_goal)
                        : INFINITY;
  t.md << "| " << i << " | " << dms << " | " << Num(c.config.forgetting.gamma_0) << " | " << Num(c.config.gains.gamma_c)
       << " | " << Ms(c.theory.tau_star) << " | " << (c.crit.found ? Ms(c.crit.tau_crit) : "n/a") << " | "
       << (c.crit.found ? Ms(c.crit.lo) + "-" + Ms(c.crit.hi) : c.crit.note) << " | " << Num(c.J) << " | " << Num(j2)
       << " | " << Num(c.nominal.omega_max) << " | " << Num(c.nominal.omega_f_max) << " | "
       << (c.bounds_held ? "yes" : "no") << " | " << (c.nominal.verdict.unstable ? "unstable" : "stable") << " |\n";
  t.csv << i << ',' << td << ',' << c.config.forgetting.gamma_0 << ',' << c.config.gains.gamma_c << ','
        << c.theory.tau_star << ',' << c.theory.tau_i << ',' << c.theory.tau_ii << ',' << c.crit.tau_crit << ','
        << c.crit.lo << ',' << c.crit.hi << ',' << c.J << ',' << j2 << ',' << c.normalised.e << ',' << c.normalised.u
        << ',' << c.normalised.du << ',' << c.nominal.omega_max << ',' << c.nominal.omega_f_max << ',' << w.wb << ','
        << w.wfb << ',' << (c.bounds_held ? 1 : 0) << ',' << c.evaluations << '\n';
  t.dat << i << ' ' << dms << ' ' << 1000 * c.theory.tau_star << ' ' << (c.crit.found ? 1000 * c.crit.tau_crit : NAN)
        << ' ' << j2 << ' ' << c.J << '\n';
  // The candidate as a tuned-parameter file (the constrained gains), so that
  // `raven margin f16 --controller tdr --tuned candidate_N.json` re-measures it.
  std::map<std::string, double> p = c.params;
  p["gamma_theta"] = c.config.gains.gamma_theta;
  p["gamma_Lambda"] = c.config.gains.gamma_Lambda;
  p["gamma_past"] = c.config.gains.gamma_past;
  p["gamma_past_r"] = c.config.gains.gamma_past_r;
  engine::WriteTextAtomic((out / ("candidate_" + std::to_string(i) + ".json")).string(),
                          f16::TunedJson({{"TDR", p}}, bo, a.budget));
}

// figs. 4-13 (J2 per candidate) and 4-14 (tau* against tau_crit), by gnuplot.
void PlotCandidates(const fs::path& out, const MarginArgs& a, const f16::MarginOptions& opt) {
  const fs::path gp = out / "figs.gp";
  std::ostringstream script;
  script << "set terminal pngcairo size 900,600\nset grid\nset key top left\n"
         << "set output " << GpPath(render::FigureOutput((out / "fig4_13_j2.png").string())) << "\n"
         << "set title 'J2 (4.81) of the TDR candidates at " << Ms(opt.design_delay) << " ms delay (tau_{goal} "
         << Ms(a.tau_goal) << " ms)'\n"
         << "set xlabel 'tau_{design} (ms)'\nset ylabel 'J2'\nset logscale y\n"
         << "plot " << GpPath(out / "candidates.dat")
         << " using 2:5 with linespoints pt 7 title 'J2', '' using 2:6 with linespoints pt 5 title "
            "'J (4.79)'\n"
         << "unset logscale y\nset output " << GpPath(render::FigureOutput((out / "fig4_14_margins.png").string()))
         << "\n"
         << "set title 'Theory-based tau* (4.74) and simulated tau_{crit} per candidate'\n"
         << "set xlabel 'candidate'\nset ylabel 'delay margin (ms)'\nset xtics 1\n"
         << "plot " << GpPath(out / "candidates.dat")
         << " using 1:3 with linespoints pt 7 title 'tau* (theory, = tau_{design})', '' using 1:4 with "
            "linespoints pt 5 title 'tau_{crit} (simulation)'\n";
  engine::WriteTextAtomic(gp.string(), script.str());
  RunGnuplot(gp);
  for (const char* f : {"fig4_13_j2.png", "fig4_14_margins.png"}) render::CommitFigureOutput((out / f).string());
}

int MarginCandidates(const MarginArgs& a) {
  const f16::MarginOptions opt = F16Options(a);
  const std::vector<double> designs_ms = ParseList("--designs", a.designs);
  if (a.budget < 0) throw UsageError("--budget", "must be >= 0, got " + std::to_string(a.budget));
  const f16::Benchmark bench = f16::MakeBenchmark(opt.design_delay);
  f16::BenchmarkOptions bo;
  bo.delay = opt.design_delay;
  bo.dT = opt.dT;
  const f16::RunSummary star = f16::RunLqrStar(bench, bo);
  const std::string path = TunedPathFor(a, opt.design_delay);
  const f16::TunedSet set = ReadTunedOrUsage(path);
  if (!set.count("TDR")) throw UsageError("--tuned", path + " has no TDR entry");
  const auto start = set.at("TDR");
  const OmegaBounds w = CandidateBounds(a, bench, bo, start, opt);
  const fs::path out = a.out.empty() ? fs::path("out/margin_candidates") : fs::path(a.out);
  if (const std::string bad = engine::MakeOutputFolder(out.string()); !bad.empty())
    throw std::invalid_argument("--out: " + bad);
  const std::string head = CandidatesHeader(a, opt, path, w);
  std::cout << head << std::flush;
  CandidateTables t;
  StartCandidateTables(t);
  int i = 0;
  for (double dms : designs_ms) {
    ++i;
    std::cerr << "candidate " << i << ": tau_design = " << dms << " ms ...\n";
    f16::Candidate c;
    try {
      c = f16::DesignCandidate(bench, star, dms / 1000.0, start, w.wb, w.wfb, opt, a.budget);
    } catch (const std::invalid_argument& e) {
      t.md << "| " << i << " | " << dms << " | - | - | - | - | - | - | - | - | - | - | infeasible: " << e.what()
           << " |\n";
      continue;
    }
    AddCandidate(t, out, i, dms, c, a, w, bo);
  }
  engine::WriteTextAtomic((out / "candidates.dat").string(), t.dat.str());
  std::cout << t.md.str();
  engine::WriteTextAtomic((out / "candidates.md").string(), head + t.md.str());
  engine::WriteTextAtomic((out / "candidates.csv").string(), t.csv.str());
  PlotCandidates(out, a, opt);
  std::cout << "wrote " << (out / "candidates.md").string()
            << ", candidates.csv, fig4_13_j2.png, fig4_14_margins.png\n";
  return 0;
}

// ------------------------------------------------------------ margin world

// The --set list of every probe: the scenario's own, every listed vehicle on
// the law under test, its design delay and the run's duration.
std::vector<std::string> WorldProbeSets(const MarginArgs& a, const WorldSpec& base, double design) {
  std::vector<std::string> sets = a.sets;
  for (int i = 0; i < base.listed_vehicles; ++i)
    sets.push_back("vehicles." + std::to_string(i) + ".controller.type=" + Lower(a.controller));
  sets.push_back("design_delay=" + Num(design, 12));
  if (a.duration > 0) sets.push_back("duration=" + Num(a.duration, 12));
  return sets;
}

// Stability of the world at true delay tau: the largest position error over
// the vehicles, sampled every 10 ms (a crash is an infinite error).
rc::StabilityVerdict WorldVerdict(const std::string& target, std::vector<std::string> sets, double tau,
                                  const rc::InstabilityCriterion& crit) {
  const double sample = 0.01;
  sets.push_back("delay=" + Num(tau, 12));
  WorldSpec spec = LoadScenario(target, sets);
  Simulation sim(spec);
  std::vector<double> trace;
  const long steps = std::lround(spec.duration_s / spec.dt_s);
  const long every = std::max(1L, std::lround(sample / spec.dt_s));
  for (long k = 0; k < steps; ++k) {
    sim.step();
    if ((k + 1) % every) continue;
    double worst = 0;
    for (int v = 0; v < sim.num_vehicles(); ++v) {
      if (sim.crashed(v))
        worst = INFINITY;
      else
        worst = std::max(worst, (sim.vehicle_state(v).p_WB - sim.command(v)).norm());
    }
    trace.push_back(worst);
    if (!std::isfinite(worst) || worst > crit.bound) break;
  }
  return rc::ClassifyTrace(trace, every * spec.dt_s, crit);
}

// Quadrotor world: the true delay (key delay) is raised with every inner loop
// designed for the scenario's delay (key design_delay).
int MarginWorld(const MarginArgs& a) {
  if (a.candidates) throw UsageError("--candidates", "the TDR candidates are an F-16 study (raven margin f16)");
  if (a.controller.empty())
    throw UsageError("--controller", "give an inner loop (baseline, mrac, cmrac, apc, bgf, capc, tdr)");
  const WorldSpec base = LoadScenario(a.target, a.sets);
  const double design = a.design_delay >= 0 ? a.design_delay : DesignDelay(base);
  const std::vector<std::string> sets = WorldProbeSets(a, base, design);
  const WorldSpec probe = LoadScenario(a.target, sets);
  { Simulation check(probe); }  // compiles the inner loops: errors surface here
  rc::InstabilityCriterion crit;
  crit.bound = a.bound;
  crit.window_s = a.window > 0 ? a.window : probe.duration_s / 4.0;
  crit.floor = a.floor;
  // The world's disturbance (a failure, a step) may come mid-run: the start is
  // no reference, so the rule late >= first is off here.
  crit.persist = std::numeric_limits<double>::infinity();
  crit.validate();
  rc::BisectionOptions b;
  b.lo = design;
  b.hi = std::max(2.0 * design, design + 0.02);
  b.tolerance = a.tolerance;
  b.max_delay = std::max(a.max_delay, b.hi);
  b.quantum = probe.dt_s;
  std::ostringstream rep;
  rep << "# Critical delay: " << a.target << ", inner loop " << a.controller << "\n\n"
      << "- inner loops designed for delay " << Ms(design) << " ms (design_delay); true delay (delay) raised, on "
      << "multiples of dt = " << Ms(probe.dt_s) << " ms; " << probe.duration_s << " s per run\n"
      << "- unstable: a crash, or the largest position error over the vehicles > " << crit.bound
      << " m, or its envelope over the last " << crit.window_s << " s >= " << crit.growth << " x that over the "
      << crit.window_s << " s before (and > " << crit.floor << " m); the rule against the first window is off\n"
      << "- bisection tolerance " << Ms(b.tolerance) << " ms, up to " << Ms(b.max_delay) << " ms\n\n";
  const rc::StabilityVerdict nominal = WorldVerdict(a.target, sets, design, crit);
  rep << "nominal run at the design delay: " << nominal.reason << "\n";
  const rc::CriticalDelay c =
      rc::FindCriticalDelay([&](double t) { return WorldVerdict(a.target, sets, t, crit).unstable; }, b);
  ReportCriticalDelay(rep, c);
  const fs::path out = a.out.empty()
                           ? fs::path("out/margin_" + fs::path(a.target).stem().string() + "_" + Lower(a.controller))
                           : fs::path(a.out);
  if (const std::string bad = engine::MakeOutputFolder(out.string()); !bad.empty())
    throw std::invalid_argument("--out: " + bad);
  WriteMarginReport(out, rep.str(), c);
  return 0;
}

int RunMargin(const MarginArgs& a) {
  CheckBounds(a);
  if (IsF16(a.target)) {
    if (a.candidates) return MarginCandidates(a);
    if (a.controller.empty()) throw UsageError("--controller", "give a law (baseline, mrac, ..., tdr, lqrstar)");
    return MarginF16(a);
  }
  if (!fs::exists(a.target))
    throw UsageError("PLANT_OR_WORLD", "'" + a.target + "' is neither a built-in plant (f16) nor a world file");
  return MarginWorld(a);
}

// ------------------------------------------------------------------ df

double PiCriticalDelay(double a_m, double gamma, double sigma, rc::CriticalDelay* detail = nullptr) {
  rc::PiSystem sys;
  sys.a_m = a_m;
  sys.gamma = gamma;
  sys.sigma = sigma;
  sys.x0 = 0.1 * sigma;
  const double lin = rc::ComputePiLoopMargins(a_m, gamma, sigma).delay_margin_s;
  // Enough periods of the crossover oscillation for the envelope test.
  const double period = 2 * 3.14159265358979 / rc::ComputePiLoopMargins(a_m, gamma, sigma).crossover_rad_s;
  const double h = std::min(1e-3, period / 1000.0);
  rc::InstabilityCriterion c;
  c.bound = 1e3 * sigma;
  c.window_s = std::max(8.0, 6 * period);
  const double duration = 4 * c.window_s;
  auto unstable = [&](double tau) {
    const auto run = rc::SimulatePiSystem(sys, tau, duration, h);
    std::vector<double> e(run.x.size());
    for (size_t i = 0; i < e.size(); ++i) e[i] = std::abs(run.x[i] - run.x_m[i]);
    return rc::ClassifyTrace(e, h, c).unstable;
  };
  rc::BisectionOptions b;
  b.lo = 0;
  b.hi = std::max(lin * 0.5, 1e-3);
  b.tolerance = std::max(2 * h, 0.005 * lin);
  b.max_delay = 100.0;
  const auto r = rc::FindCriticalDelay(unstable, b);
  if (detail) *detail = r;
  return r.found ? r.tau_crit : NAN;
}

void CheckDfArgs(const DfArgs& a) {
  if (!(a.a_m < 0) || !std::isfinite(a.a_m))
    throw UsageError("--am", "must be < 0 (a stable reference model), got " + Num(a.a_m));
  if (!(a.gamma > 0) || !std::isfinite(a.gamma)) throw UsageError("--gamma", "must be > 0, got " + Num(a.gamma));
  if (!(a.sigma > 0) || !std::isfinite(a.sigma)) throw UsageError("--sigma", "must be > 0, got " + Num(a.sigma));
}

// N(A) (4.15) against the simulated nonlinearity, and the approximate loop's
// margins (4.16); returns those margins.
rc::PiLoopMargins ReportDescribingFunction(std::ostream& rep, const DfArgs& a) {
  rep << "# Describing function of the single pi-function loop (thesis 4.1), a_m = " << a.a_m << ", gamma = " << a.gamma
      << ", sigma = " << a.sigma << "\n\n"
      << "N(A) (4.15) against b1/A of the simulated nonlinearity (figs. 4-3/4-4; 20000 midpoint steps per "
         "period, omega = 2 rad/s):\n\n| A | N(A) (4.15) | simulated b1/A | difference |\n|---|---|---|---|\n";
  for (double r : {0.51, 0.6, 0.75, 1.0, 1.5, 2.0, 4.0, 10.0}) {
    const double A = r * a.sigma;
    const double n = rc::DescribingFunction(A, a.sigma, a.gamma);
    const double s = rc::SimulatedFirstHarmonic(A, a.sigma, a.gamma, 2.0) / A;
    rep << "| " << Num(A) << " | " << Num(n, 6) << " | " << Num(s, 6) << " | " << Num(s - n, 2) << " |\n";
  }
  const rc::PiLoopMargins m = rc::ComputePiLoopMargins(a.a_m, a.gamma, a.sigma);
  rep << "\n-1/N(A) for A > sigma/2 covers (-inf, " << Num(-1.0 / a.gamma) << "] on the negative real axis.\n"
      << "G(jw) = 1/(jw (jw - a_m)) (4.16) phase crossover: "
      << (std::isfinite(m.phase_crossover_rad_s) ? Num(m.phase_crossover_rad_s) + " rad/s" : std::string("none"))
      << "\nlimit cycle: "
      << (m.limit_cycle ? "yes, A = " + Num(m.limit_cycle_amplitude) + " at " + Num(m.limit_cycle_omega) + " rad/s"
                        : std::string("none (the curves do not meet)"))
      << "\ngain margin: " << (std::isfinite(m.gain_margin) ? Num(m.gain_margin) : std::string("infinite"))
      << "\nphase margin (worst case N = gamma): " << Num(m.phase_margin_deg) << " deg at " << Num(m.crossover_rad_s)
      << " rad/s, i.e. a delay margin of " << Ms(m.delay_margin_s) << " ms for the approximate loop\n\n";
  return m;
}

// The margins for each gamma against the simulated critical delay; also margins.dat.
void ReportMarginsOverGamma(std::ostream& rep, const DfArgs& a, const std::vector<double>& gammas,
                            const fs::path& out) {
  rep << "Margins as gamma varies, against the critical delay of the simulated scalar system (4.1)-(4.5) (x(0) = "
         "0.1 sigma, r = 0, theta = 0; bisection on the same envelope criterion):\n\n"
      << "| gamma | crossover (rad/s) | phase margin (deg) | delay margin PM/w_c (ms) | simulated tau_crit (ms) |\n"
      << "|---|---|---|---|---|\n";
  std::ostringstream dat;
  dat << "# gamma pm_deg dm_ms sim_ms\n";
  for (double g : gammas) {
    const rc::PiLoopMargins mg = rc::ComputePiLoopMargins(a.a_m, g, a.sigma);
    const double sim = a.no_sim ? NAN : PiCriticalDelay(a.a_m, g, a.sigma);
    rep << "| " << Num(g) << " | " << Num(mg.crossover_rad_s) << " | " << Num(mg.phase_margin_deg) << " | "
        << Ms(mg.delay_margin_s) << " | " << (std::isfinite(sim) ? Ms(sim) : std::string("-")) << " |\n";
    dat << g << ' ' << mg.phase_margin_deg << ' ' << 1000 * mg.delay_margin_s << ' ' << 1000 * sim << '\n';
  }
  engine::WriteTextAtomic((out / "margins.dat").string(), dat.str());
}

// Beyond the margin: the describing function's limit cycle against the simulation.
void ReportBeyondMargin(std::ostream& rep, const DfArgs& a, const rc::PiLoopMargins& m) {
  rep << "\nBeyond the margin (gamma = " << a.gamma
      << "): the harmonic balance N(A) G(jw) e^{-jw tau} = -1 "
         "against the simulated system (x(0) = 0.1 sigma; last quarter of 80 s: max |x|, frequency from zero "
         "crossings):\n\n| tau (ms) | tau / margin | predicted A | simulated max abs(x) | predicted w (rad/s) | "
         "simulated w (rad/s) |\n|---|---|---|---|---|---|\n";
  rc::PiSystem sys;
  sys.a_m = a.a_m;
  sys.gamma = a.gamma;
  sys.sigma = a.sigma;
  sys.x0 = 0.1 * a.sigma;
  for (double f : {1.1, 1.25, 1.5, 2.0, 3.0}) {
    const double tau = f * m.delay_margin_s;
    const rc::DelayedLimitCycle lc = rc::PiDelayedLimitCycle(a.a_m, a.gamma, a.sigma, tau);
    const double h = std::min(1e-3, 2 * 3.14159265358979 / lc.omega / 1000.0);
    const double T = 80.0;
    const auto run = rc::SimulatePiSystem(sys, tau, T, h);
    double peak = 0;
    int crossings = 0;
    const size_t from = run.x.size() * 3 / 4;
    for (size_t i = from; i < run.x.size(); ++i) {
      peak = std::max(peak, std::abs(run.x[i]));
      if (i > from && (run.x[i] > 0) != (run.x[i - 1] > 0)) ++crossings;
    }
    const double w_sim = crossings / 2.0 / (T / 4.0) * 2 * 3.14159265358979;
    rep << "| " << Ms(tau) << " | " << f << " | " << Num(lc.amplitude) << " | " << Num(peak) << " | " << Num(lc.omega)
        << " | " << Num(w_sim) << " |\n";
  }
}

// Nyquist data (fig. 4-5): G(jw) over five decades and -1/N(A) for A > sigma/2.
void WriteNyquistData(const fs::path& out, const DfArgs& a) {
  std::ostringstream ny;
  for (int i = 0; i <= 2000; ++i) {
    const double w = 1e-2 * std::pow(1e5, i / 2000.0);
    const auto G = rc::pi_loop_G(a.a_m, w);
    ny << G.real() << ' ' << G.imag() << ' ' << w << '\n';
  }
  engine::WriteTextAtomic((out / "nyquist_G.dat").string(), ny.str());
  std::ostringstream nn;
  for (int i = 1; i <= 400; ++i) {
    const double A = 0.5 * a.sigma * (1.0 + 0.002 * i * i / 4.0);
    nn << -1.0 / rc::DescribingFunction(A, a.sigma, a.gamma) << " 0 " << A << '\n';
  }
  engine::WriteTextAtomic((out / "nyquist_N.dat").string(), nn.str());
}

// fig. 4-5 (Nyquist) and the margins against gamma, by gnuplot.
void PlotDf(const fs::path& out, const DfArgs& a) {
  const double x0 = -4.0 / a.gamma, span = std::max(4.0 / a.gamma, 2.0 / (a.a_m * a.a_m));
  const fs::path gp = out / "df.gp";
  std::ostringstream script;
  script << "set terminal pngcairo size 900,700\nset grid\nset key bottom left\n"
         << "set output " << GpPath(render::FigureOutput((out / "fig4_5_nyquist.png").string())) << "\n"
         << "set title 'Nyquist: G(jw) = 1/(jw(jw - a_m)) and -1/N(A), a_m = " << a.a_m << ", gamma = " << a.gamma
         << "'\nset xlabel 'Re'\nset ylabel 'Im'\n"
         << "set xrange [" << std::min(x0, -span) << ":" << 0.3 * span << "]\nset yrange [" << -span << ":"
         << 0.3 * span << "]\n"
         << "plot " << GpPath(out / "nyquist_G.dat") << " using 1:2 with lines lw 2 title 'G(jw), w > 0', "
         << GpPath(out / "nyquist_G.dat") << " using 1:(-$2) with lines dt 2 title 'G(-jw)', "
         << GpPath(out / "nyquist_N.dat") << " using 1:2 with lines lw 4 title '-1/N(A), A > sigma/2'\n"
         << "set output " << GpPath(render::FigureOutput((out / "df_margins.png").string())) << "\nset key top right\n"
         << "set title 'Approximate loop: phase and delay margins vs gamma (a_m = " << a.a_m << ")'\n"
         << "set xlabel 'gamma'\nset logscale xy\nset xrange [*:*]\nset yrange [*:*]\n"
         << "set ylabel 'delay margin (ms)'\nset y2label 'phase margin (deg)'\nset y2tics\nset y2range [0:90]\n"
         << "plot " << GpPath(out / "margins.dat")
         << " using 1:3 with linespoints pt 7 title 'PM / w_c (describing function)', '' using 1:4 with "
            "points pt 6 ps 2 title 'simulated tau_{crit} of (4.1)-(4.5)', '' using 1:2 axes x1y2 with "
            "lines dt 2 title 'phase margin (right axis)'\n";
  engine::WriteTextAtomic(gp.string(), script.str());
  RunGnuplot(gp);
  for (const char* f : {"fig4_5_nyquist.png", "df_margins.png"}) render::CommitFigureOutput((out / f).string());
}

int RunDf(const DfArgs& a) {
  CheckDfArgs(a);
  const std::vector<double> gammas = ParseList("--gammas", a.gammas);
  const fs::path out(a.out);
  if (const std::string bad = engine::MakeOutputFolder(out.string()); !bad.empty())
    throw std::invalid_argument("--out: " + bad);
  std::ostringstream rep;
  const rc::PiLoopMargins m = ReportDescribingFunction(rep, a);
  ReportMarginsOverGamma(rep, a, gammas, out);
  if (!a.no_sim) ReportBeyondMargin(rep, a, m);
  WriteNyquistData(out, a);
  PlotDf(out, a);
  std::cout << rep.str();
  engine::WriteTextAtomic((out / "df.md").string(), rep.str());
  std::cout << "\nwrote " << (out / "df.md").string() << ", fig4_5_nyquist.png, df_margins.png\n";
  return 0;
}

// ------------------------------------------------------------------ gains

void PrintGains(std::ostream& os, const rc::AdaptiveModel& M, const rc::Gains323Result& g,
                const std::vector<std::string>& labels) {
  const Eigen::IOFormat fmt(5, 0, " ", "\n", "  [", "]");
  os << "K_x (u = K_x x, (3.10)):\n" << M.K_x.format(fmt) << "\n";
  os << "reference model A_m eigenvalues:";
  for (auto l : M.A_m.eigenvalues()) os << " " << Num(l.real()) << (l.imag() >= 0 ? "+" : "") << Num(l.imag()) << "i";
  os << "\ntau_min (smallest time constant of A_m) = " << Num(g.tau_min) << " s\n"
     << "p = ||B^T P||_2 (P from A_m^T P + P A_m = -Q (4.58)) = " << Num(g.p_norm) << "\n"
     << "r_max = " << Num(g.r_max) << "\nGamma_0 = " << Num(g.gamma0) << "\n"
     << "theta_bar* (3.24), one column per input:\n"
     << g.theta_bar.format(fmt) << "\n"
     << "regressor | vartheta (row sums) | Gamma (3.23)\n";
  for (Eigen::Index i = 0; i < g.gamma.size(); ++i)
    os << "  " << (i < static_cast<Eigen::Index>(labels.size()) ? labels[i] : "#" + std::to_string(i)) << " | "
       << Num(g.vartheta(i), 6) << " | " << Num(g.gamma(i), 6) << "\n";
}

int RunGains(const GainsArgs& a) {
  if (!std::isnan(a.lambda_bar) && !(a.lambda_bar > 0))
    throw UsageError("--lambda-bar", "must be > 0, got " + Num(a.lambda_bar));
  if (!std::isnan(a.r_max) && !(a.r_max > 0)) throw UsageError("--r-max", "must be > 0, got " + Num(a.r_max));
  if (!(a.gamma0 >= 0)) throw UsageError("--gamma0", "must be >= 0, got " + Num(a.gamma0));
  if (IsF16(a.target)) {
    const f16::Benchmark bench = f16::MakeBenchmark(0.0);
    rc::AdaptiveConfig cfg = rc::Table41Config(rc::Law::MRAC);
    cfg.gains.gamma_theta = 1.0;
    const rc::AdaptiveModel M = rc::CompileAdaptive(cfg, bench.nominal, bench.lqr.K_x, 0.01);
    const double lb = a.lambda_bar > 0 ? a.lambda_bar : 0.5;  // (4.77)
    const double rm = a.r_max > 0 ? a.r_max : 0.1;            // |alpha_cmd| <= 0.1 rad
    const auto g = rc::Gains323(M, Eigen::VectorXd::Constant(1, lb), rm, a.gamma0, false, false);
    std::cout << "(3.23) gains, F-16 (4.75)-(4.76) with LQR baseline; Lambda_bar = " << lb << " (4.77), regressor x\n";
    PrintGains(std::cout, M, g, {"alpha", "q", "e_yI"});
    return 0;
  }
  if (!fs::exists(a.target))
    throw UsageError("PLANT_OR_WORLD", "'" + a.target + "' is neither a built-in plant (f16) nor a world file");
  const WorldSpec spec = LoadScenario(a.target, a.sets);
  int shown = 0;
  for (const auto& v : spec.vehicles) {
    if (v.controller.type == "hover_pd") continue;
    vehicles::InnerLoopConfig cfg = v.controller.inner;
    if (cfg.law == "baseline") cfg.law = "mrac";  // the gains are those an adaptive loop would get
    const vehicles::RotorSetModel rotors = vehicles::RotorSetModel::FromParams(v.params, spec.physics.gravity_mps2);
    const vehicles::InnerLoopModel m =
        vehicles::CompileInnerLoop(cfg, rotors, 1.0 / spec.rates.controller_hz, DesignDelay(spec), {});
    const double lb = a.lambda_bar > 0 ? a.lambda_bar : cfg.lambda_bar;
    const double rm = a.r_max > 0 ? a.r_max : cfg.r_max;
    const auto g = rc::Gains323(m.model, Eigen::VectorXd::Constant(m.model.m, lb), rm, a.gamma0, true, true);
    std::cout << "(3.23) gains, vehicle " << v.name << " (" << cfg.law << " regressor [x_t, r, 1]); Lambda_bar = " << lb
              << " I\n";
    PrintGains(std::cout, m.model, g, {"x", "vx", "y",  "vy", "z",    "vz",  "phi", "p",   "theta", "q", "psi",
                                       "r", "Ix", "Iy", "Iz", "Ipsi", "r_x", "r_y", "r_z", "r_psi", "1"});
    if (++shown == 1 && spec.vehicles.size() > 1)
      std::cout << "(further vehicles share the design unless their params differ)\n";
    break;
  }
  if (!shown) throw UsageError("PLANT_OR_WORLD", a.target + " has no vehicle with an inner loop (all hover_pd)");
  return 0;
}

}  // namespace

// The commands' bodies: each prints its result (or one error line) and
// throws CommandFailed with the exit code on failure.
void RunMarginCommand(const MarginArgs& a) {
  Guarded([&] { return RunMargin(a); });
}
void RunDfCommand(const DfArgs& a) {
  Guarded([&] { return RunDf(a); });
}
void RunGainsCommand(const GainsArgs& a) {
  Guarded([&] { return RunGains(a); });
}

}  // namespace raven::worlds
