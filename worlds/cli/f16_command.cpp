#include "worlds/cli/commands.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include <CLI/CLI.hpp>

#include "engine/format.h"
#include "engine/log.h"
#include "worlds/cli/internal/common.h"
#include "worlds/experiments/data_paths.h"
#include "worlds/sim/simulation.h"

#include "worlds/experiments/f16/f16.h"

namespace raven::f16 {
namespace rc = raven::control;
namespace fs = std::filesystem;

namespace {

namespace cli = raven::worlds::cli;

// The most steps one run of the benchmark takes (40 s at 10 ms is 4000).
constexpr double kMaxSteps = 1e7;

struct CommandOptions {
  bool design = false;
  bool tune = false;
  bool motivation = false;
  bool series = false;
  double delay = -1.0;
  double dT = 0.01;
  double duration = 40.0;
  int budget = 1500;
  std::string out = "out/f16";  // as every command writes under out/
  std::string tuned;
  // Readings of the thesis (defaults are BenchmarkOptions' own, see worlds/f16/RESULTS.md).
  std::string forgetting_norm = rc::ForgettingNormName(BenchmarkOptions{}.forgetting_norm);
  std::string regressor = BenchmarkOptions{}.delayed_regressor ? "delayed" : "current";
  std::string lqr_error = LqrErrorName(BenchmarkOptions{}.lqr_error);
};

// The readings of CommandOptions into the benchmark options.
void ApplyReadings(const CommandOptions& o, BenchmarkOptions& opt) {
  opt.forgetting_norm = o.forgetting_norm == "frobenius" ? rc::ForgettingNorm::Frobenius : rc::ForgettingNorm::Spectral;
  opt.delayed_regressor = o.regressor == "delayed";
  opt.lqr_error = o.lqr_error == "reference" ? LqrError::Reference : LqrError::Own;
}

const rc::Law kLaws[] = {rc::Law::Baseline, rc::Law::MRAC, rc::Law::APC, rc::Law::CMRAC,
                         rc::Law::BGF,      rc::Law::CAPC, rc::Law::TDR};

std::string TunedName(double delay) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "tau%03ld.json", std::lround(delay * 1000.0));
  return buf;
}

std::string Fmt(const Eigen::MatrixXd& M) {
  std::ostringstream os;
  os << std::setprecision(6) << M;
  return os.str();
}

void PrintDesign(const Benchmark& b) {
  std::cout << "F-16 short period (4.75)-(4.76) with integrated alpha error (4.78)\n"
            << "A =\n"
            << Fmt(b.nominal.A) << "\nB =\n"
            << Fmt(b.nominal.B) << "\n"
            << "LQR Q = diag(0, 0, 100), R = 1; u = K_x x (3.10)\n"
            << "K_x (Raven)  = " << std::setprecision(6) << b.lqr.K_x << "\n"
            << "K_x (thesis) = 10.8786 6.0589 10\n";
  const Eigen::RowVector3d thesis(10.8786, 6.0589, 10.0);
  const Eigen::RowVector3d mine = b.lqr.K_x.row(0);
  std::cout << "K_x (Raven) - K_x (thesis) = " << (mine - thesis) << " (relative "
            << (mine - thesis).norm() / thesis.norm() << ")\n"
            << "CARE relative residual = " << b.lqr.care.relative_residual << "\n";
  const auto range = LqrRoundingRange();
  std::cout << "K_x range over the +-5e-5 roundings of A_p, B_p in (4.76): [" << range.first << "] .. [" << range.second
            << "]\n"
            << "A_m eigenvalues = " << b.lqr.A_m.eigenvalues().transpose() << "\n";
  const Eigen::MatrixXd P = rc::SolveLyapunov(b.lqr.A_m, Eigen::MatrixXd::Identity(3, 3));
  std::cout << "P (A_m^T P + P A_m = -I, (4.58)) =\n"
            << Fmt(P) << "\n"
            << "Lyapunov relative residual = " << rc::LyapunovResidual(b.lqr.A_m, P, Eigen::MatrixXd::Identity(3, 3))
            << "\nLQR* (true plant) K_x = " << b.lqr_star.K_x << "\n"
            << "critical delay on the true plant (10 ms grid, |alpha| > 0.5 rad within 120 s): baseline "
            << CriticalDelay(false) * 1000 << " ms, LQR* " << CriticalDelay(true) * 1000 << " ms\n";
}

void WriteSeries(const std::string& path, const RunSummary& r) {
  std::ostringstream f;
  f << "t,alpha_cmd,alpha,alpha_m,q,delta_e,Lambda_hat\n";
  const auto& s = r.series;
  for (size_t i = 0; i < s.t.size(); ++i)
    f << s.t[i] << ',' << s.alpha_cmd[i] << ',' << s.alpha[i] << ',' << s.alpha_m[i] << ',' << s.q[i] << ','
      << s.delta_e[i] << ',' << s.Lambda_hat[i] << '\n';
  engine::WriteTextAtomic(path, f.str());
}

std::string Num(double v) { return engine::Significant(v, 3); }

// --tune: every law with free parameters tuned against LQR*, the set
// written to --out; returns the file's path.
std::string TuneAll(const CommandOptions& o, const Benchmark& bench, const BenchmarkOptions& opt,
                    const RunSummary& star) {
  TunedSet set;
  TuneOptions topt;
  topt.budget = o.budget;
  for (rc::Law law : kLaws) {
    if (FreeParameters(law).empty()) continue;
    const TuneResult t = Tune(law, bench, opt, star, topt);
    std::cerr << "tuned " << rc::LawName(law) << ": J = " << t.J << " after " << t.evaluations << " evaluations ("
              << Num(t.seconds) << " s)\n";
    set[rc::LawName(law)] = t.params;
  }
  const std::string tuned_path = (fs::path(o.out) / TunedName(opt.delay)).string();
  engine::WriteTextAtomic(tuned_path, TunedJson(set, opt, o.budget));
  std::cerr << "wrote " << tuned_path << "\n";
  return tuned_path;
}

// The table's files in --out: table_tauNNN.md (with build and parameter file) and table_tauNNN.csv.
void WriteTable(const CommandOptions& o, const BenchmarkOptions& opt, const std::string& tuned_path,
                const std::string& md, const std::string& csv) {
  const std::string stem = "table_" + TunedName(opt.delay).substr(0, 6);
  std::ostringstream head;
  head << "F-16 benchmark, tau = " << opt.delay * 1000 << " ms (normalised by LQR*, (4.80)); build "
       << worlds::BuildHash() << "; parameters " << tuned_path << "\n\n";
  engine::WriteTextAtomic((fs::path(o.out) / (stem + ".md")).string(), head.str() + md);
  engine::WriteTextAtomic((fs::path(o.out) / (stem + ".csv")).string(), csv);
  std::cout << "\nwrote " << (fs::path(o.out) / (stem + ".md")).string() << " and .csv\n";
}

int RunTable(const CommandOptions& o) {
  BenchmarkOptions opt;
  opt.dT = o.dT;
  opt.duration = o.duration;
  opt.delay = o.delay;
  ApplyReadings(o, opt);
  opt.validate();
  const Benchmark bench = MakeBenchmark(opt.delay);
  std::string tuned_path = o.tuned.empty() ? worlds::F16TunedDir() + "/" + TunedName(opt.delay) : o.tuned;
  if (!o.tune) ReadTuned(tuned_path);  // fail early, before writing anything
  // One writer per folder, as every other command: two runs into one folder
  // would mix their files.
  if (const std::string bad = cli::CheckOutDir(o.out); !bad.empty()) throw std::invalid_argument(bad);
  const RunSummary star = RunLqrStar(bench, opt, o.series);
  if (o.tune) tuned_path = TuneAll(o, bench, opt, star);
  const TunedSet tuned = ReadTuned(tuned_path);  // tables always come from the file
  if (const std::string m = TunedMismatch(tuned_path, opt); !m.empty()) std::cerr << "warning: " << m << "\n";
  std::cout << "F-16, tau = " << opt.delay * 1000 << " ms, dT = " << opt.dT << " s, " << opt.duration
            << " s; parameters from " << tuned_path << "\nreadings: forgetting norm "
            << rc::ForgettingNormName(opt.forgetting_norm) << ", regressor of MRAC/CMRAC/BGF "
            << (opt.delayed_regressor ? "delayed" : "current") << ", LQR* error " << LqrErrorName(opt.lqr_error)
            << "\n\n";
  std::ostringstream md, csv;
  md << "| law | e_bar | delta_e_bar | delta_e_dot_bar | J | diverged |\n|---|---|---|---|---|---|\n";
  csv << "law,delay_s,e_bar,delta_e_bar,delta_e_dot_bar,J,diverged,e_norm,e_cmd_norm,e_cmd_bar,u_norm,du_norm,"
         "max_abs_u_deg,lambda_floor_hits\n";
  auto row = [&](const RunSummary& r) {
    const Normalised n = Normalise(r, star);
    md << "| " << r.law << " | " << Num(n.e) << " | " << Num(n.u) << " | " << Num(n.du) << " | " << Num(n.J) << " | "
       << (r.diverged ? "yes" : "no") << " |\n";
    csv << r.law << ',' << opt.delay << ',' << n.e << ',' << n.u << ',' << n.du << ',' << n.J << ','
        << (r.diverged ? 1 : 0) << ',' << r.e_norm << ',' << r.e_cmd_norm << ',' << r.e_cmd_norm / star.e_cmd_norm
        << ',' << r.u_norm << ',' << r.du_norm << ',' << r.max_abs_u << ',' << r.floor_hits << '\n';
  };
  for (rc::Law law : kLaws) {
    std::map<std::string, double> params;
    auto it = tuned.find(rc::LawName(law));
    if (it != tuned.end())
      params = it->second;
    else if (!FreeParameters(law).empty())
      std::cerr << "warning: " << rc::LawName(law) << " not in " << tuned_path << "; using defaults\n";
    const auto cfg = MakeConfig(law, params, bench, opt);
    const RunSummary r = RunLaw(bench, opt, cfg, bench.lqr.K_x, o.series);
    row(r);
    if (o.series)
      WriteSeries((fs::path(o.out) /
                   ("series_" + std::string(rc::LawName(law)) + "_" + TunedName(opt.delay).substr(0, 6) + ".csv"))
                      .string(),
                  r);
  }
  row(star);
  if (o.series)
    WriteSeries((fs::path(o.out) / ("series_LQRstar_" + TunedName(opt.delay).substr(0, 6) + ".csv")).string(), star);
  std::cout << md.str();
  WriteTable(o, opt, tuned_path, md.str(), csv.str());
  return 0;
}

int RunMotivation(const CommandOptions& o) {
  BenchmarkOptions opt0;
  opt0.dT = o.dT;
  opt0.duration = o.duration;
  opt0.delay = 0.0;
  ApplyReadings(o, opt0);
  BenchmarkOptions opt40 = opt0;
  opt40.delay = 0.04;
  opt0.validate();
  opt40.validate();
  // One writer per folder, as every other command: two runs into one folder
  // would mix their files.
  if (const std::string bad = cli::CheckOutDir(o.out); !bad.empty()) throw std::invalid_argument(bad);
  const Benchmark b0 = MakeBenchmark(0.0), b40 = MakeBenchmark(0.04);
  const RunSummary star0 = RunLqrStar(b0, opt0), star40 = RunLqrStar(b40, opt40);
  std::string tuned_path = o.tuned.empty() ? worlds::F16TunedDir() + "/" + TunedName(0.0) : o.tuned;
  if (o.tune) {
    TuneOptions topt;
    topt.budget = o.budget;
    const TuneResult t = Tune(rc::Law::MRAC, b0, opt0, star0, topt);
    std::cerr << "tuned MRAC at tau = 0: J = " << t.J << " after " << t.evaluations << " evaluations\n";
    tuned_path = (fs::path(o.out) / TunedName(0.0)).string();
    engine::WriteTextAtomic(tuned_path, TunedJson({{"MRAC", t.params}}, opt0, o.budget));
  }
  const TunedSet tuned = ReadTuned(tuned_path);
  if (const std::string m = TunedMismatch(tuned_path, opt0); !m.empty()) std::cerr << "warning: " << m << "\n";
  if (!tuned.count("MRAC")) throw std::runtime_error(tuned_path + " has no MRAC entry");
  auto mrac = tuned.at("MRAC");
  auto low = mrac;
  for (auto& [k, v] : low)
    if (k.rfind("gamma", 0) == 0) v /= 100.0;  // every adaptive gain cut 100 times
  struct Case {
    std::string name;
    RunSummary run;
    const RunSummary* star;
  };
  std::vector<Case> cases;
  cases.push_back({"LQR_tau0", RunLaw(b0, opt0, rc::Table41Config(rc::Law::Baseline), b0.lqr.K_x, true), &star0});
  cases.push_back({"MRAC_tau0", RunLaw(b0, opt0, MakeConfig(rc::Law::MRAC, mrac, b0, opt0), b0.lqr.K_x, true), &star0});
  cases.push_back(
      {"MRAC_tau40", RunLaw(b40, opt40, MakeConfig(rc::Law::MRAC, mrac, b40, opt40), b40.lqr.K_x, true), &star40});
  cases.push_back({"MRAC_low_gain_tau40",
                   RunLaw(b40, opt40, MakeConfig(rc::Law::MRAC, low, b40, opt40), b40.lqr.K_x, true), &star40});
  std::cout << "40 ms motivational case (figs. 4-6..4-8); MRAC gains from " << tuned_path << "\n\n"
            << "| case | e_bar | delta_e_bar | delta_e_dot_bar | max abs delta_e (deg) | diverged "
               "|\n|---|---|---|---|---|---|\n";
  for (const auto& c : cases) {
    const Normalised n = Normalise(c.run, *c.star);
    std::cout << "| " << c.name << " | " << Num(n.e) << " | " << Num(n.u) << " | " << Num(n.du) << " | "
              << Num(c.run.max_abs_u) << " | " << (c.run.diverged ? "yes" : "no") << " |\n";
    WriteSeries((fs::path(o.out) / ("motivation_" + c.name + ".csv")).string(), c.run);
  }
  std::cout << "\n(normalised by LQR* at the same delay); series in " << o.out << "/motivation_*.csv\n";
  return 0;
}

// The delays of the thesis's tables 4.2 and 4.3, run when no --delay (nor --design or --motivation) is given.
const double kThesisDelays[] = {0.08, 0.25};

int RunCommand(const CommandOptions& o) {
  // Bounded work (a mistyped duration must not run for days): each run steps duration / dT times.
  const double steps = o.duration / o.dT;
  if (steps > kMaxSteps)
    throw std::invalid_argument("--duration " + engine::Significant(o.duration, 6) + " s at --dt " +
                                engine::Significant(o.dT, 6) + " s is " + engine::Significant(steps, 3) +
                                " steps per run; at most " + engine::Significant(kMaxSteps, 3));
  if (o.design) PrintDesign(MakeBenchmark(0.0));
  if (o.motivation) RunMotivation(o);
  if (o.delay >= 0) RunTable(o);
  if (o.design || o.motivation || o.delay >= 0) return 0;
  if (!o.tuned.empty()) throw std::invalid_argument("--tuned: a tuned file is for one delay; give --delay with it");
  std::cout << "no --delay: the thesis's tables, tau = 80 ms (table 4.2) and 250 ms (table 4.3)\n\n";
  for (const double delay : kThesisDelays) {
    CommandOptions at = o;
    at.delay = delay;
    RunTable(at);
    std::cout << "\n";
  }
  return 0;
}

// A one-line validator: a finite number, > 0 (strict) or >= 0, and at most
// `max` `unit` when one is given.
CLI::Validator NumberCheck(bool strict, double max = INFINITY, const char* unit = "") {
  return CLI::Validator(
      [strict, max, unit](std::string& in) -> std::string {
        try {
          size_t used = 0;
          const double v = std::stod(in, &used);
          if (used == in.size() && std::isfinite(v) && (strict ? v > 0 : v >= 0) && v <= max) return {};
        } catch (const std::exception&) {
        }
        std::string shown = in.size() > 40 ? in.substr(0, 40) + "..." : in;
        return std::string("must be a number ") + (strict ? "> 0" : ">= 0") +
               (std::isfinite(max) ? " and at most " + engine::Significant(max, 6) + " " + unit : std::string()) +
               ", got '" + shown + "'";
      },
      strict ? "POSITIVE" : "NONNEGATIVE");
}

}  // namespace

}  // namespace raven::f16

namespace raven::worlds {
using namespace raven::f16;

void AddF16Command(CLI::App& app) {
  auto opts = std::make_shared<CommandOptions>();
  CLI::App* sub = app.add_subcommand("f16", "F-16 short-period time-delay benchmark (thesis 4.2.3, tables 4.2-4.3)");
  sub->add_flag("--design", opts->design, "print the LQR design: K_x vs the thesis, A_m eigenvalues, P");
  sub->add_option("--delay", opts->delay,
                  "input delay tau in s (a multiple of --dt); prints the table for it "
                  "(default, without --design or --motivation: 0.08 and 0.25, tables 4.2-4.3); "
                  "at most 1.5 s")
      ->check(NumberCheck(false, kMaxDelayS, "s (the longest delay the benchmark is flown at)"));
  sub->add_flag("--tune", opts->tune, "tune every law with NLopt first and write the tuned file to --out");
  sub->add_option("--budget", opts->budget, "objective evaluations per law when tuning")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  sub->add_option("--out", opts->out, "Output folder")->capture_default_str();
  sub->add_option("--tuned", opts->tuned,
                  "tuned-parameter JSON to read (default: worlds/experiments/f16/tuned/tauNNN.json in the data folder, "
                  "see raven --version)");
  sub->add_flag("--motivation", opts->motivation, "the 40 ms case: MRAC tuned at 0 ms, and with gains / 100");
  sub->add_flag("--series", opts->series, "also write every law's time series as CSV");
  sub->add_option("--forgetting-norm", opts->forgetting_norm,
                  "||Gamma^T Gamma|| of (4.50): spectral (induced norm) or frobenius (||Gamma||_F^2)")
      ->check(CLI::IsMember({"spectral", "frobenius"}))
      ->capture_default_str();
  sub->add_option("--regressor", opts->regressor,
                  "MRAC/CMRAC/BGF adapt with u, phi at t - tau as (4.35) (delayed) or at t (current)")
      ->check(CLI::IsMember({"delayed", "current"}))
      ->capture_default_str();
  sub->add_option("--lqr-error", opts->lqr_error,
                  "e_LQR* of (4.80) against the nominal reference model (reference) or LQR*'s own closed loop (own)")
      ->check(CLI::IsMember({"reference", "own"}))
      ->capture_default_str();
  sub->add_option("--dt", opts->dT, "controller and simulation step in s; at most 0.1")
      ->check(NumberCheck(true, 0.1, "s (the short period's time constants are about 0.5 s)"))
      ->capture_default_str();
  sub->add_option("--duration", opts->duration, "simulated time per run in s; at most 3600")
      ->check(NumberCheck(true, 3600.0, "s (as a scenario's duration)"))
      ->capture_default_str();
  sub->callback([opts] {
    int code = 0;
    try {
      code = RunCommand(*opts);
    } catch (const std::exception& e) {
      std::cerr << "raven f16: error: " << e.what() << "\n";
      code = 2;
    }
    if (code != 0) throw CLI::RuntimeError(code);
  });
}

}  // namespace raven::worlds
