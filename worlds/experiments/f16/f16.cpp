#include "worlds/experiments/f16/f16.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>
#include <nlopt.hpp>

#include "worlds/experiments/f16/search.h"

namespace raven::f16 {
namespace rc = raven::control;

double AlphaCommand(double t) {
  constexpr double kPi = 3.14159265358979323846;
  if (t < 1.0) return 0.0;
  if (t < 10.0) return 0.1;
  if (t < 15.0) return 0.1 - 0.2 * (t - 10.0) / 5.0;
  if (t < 22.0) return -0.1;
  if (t < 30.0) return 0.05 + 0.05 * std::sin(2.0 * kPi * 0.2 * (t - 22.0));
  return 0.0;
}

const char* LqrErrorName(LqrError e) {
  return e == LqrError::Reference ? "reference" : e == LqrError::Own ? "own" : "?";
}

void BenchmarkOptions::validate() const {
  if (!(dT > 0) || !std::isfinite(dT)) throw std::invalid_argument("dT must be > 0 s, got " + std::to_string(dT));
  if (!(duration > dT) || !std::isfinite(duration))
    throw std::invalid_argument("duration must be > dT, got " + std::to_string(duration));
  if (!(diverge > 0)) throw std::invalid_argument("diverge must be > 0");
  if (!(delay <= kMaxDelayS)) {
    std::ostringstream os;
    os << "delay must be at most " << kMaxDelayS << " s, got " << delay;
    throw std::invalid_argument(os.str());
  }
  rc::DelaySteps(delay, dT, "delay");
}

Benchmark MakeBenchmark(double delay) {
  Benchmark b;
  Eigen::MatrixXd A_p(2, 2), B_p(2, 1), C_p(1, 2);
  A_p << -1.0189, 0.9051, 0.8223, -1.0774;  // (4.76)
  B_p << -0.0022, -0.1756;                  // per degree of elevator
  C_p << 1.0, 0.0;                          // output alpha
  b.nominal = rc::AugmentOutputIntegral(A_p, B_p, C_p, delay);
  b.truth.Lambda = Eigen::MatrixXd::Constant(1, 1, 0.5);  // (4.77)
  b.truth.K_pert = Eigen::MatrixXd::Zero(1, 3);
  b.truth.K_pert << -4.6839, -9.8197, 0.0;
  b.Q_lqr = Eigen::Vector3d(0.0, 0.0, 100.0).asDiagonal();
  b.R_lqr = Eigen::MatrixXd::Identity(1, 1);
  b.lqr = rc::Lqr(b.nominal.A, b.nominal.B, b.Q_lqr, b.R_lqr);
  const Eigen::MatrixXd B_true = b.nominal.B * b.truth.Lambda;
  const Eigen::MatrixXd A_true = b.nominal.A + B_true * b.truth.K_pert;
  b.lqr_star = rc::Lqr(A_true, B_true, b.Q_lqr, b.R_lqr);
  return b;
}

namespace {

// ref: if given, the tracking error is measured against this reference model
// (ZOH of A_m, B_c, driven by r(t - tau)) instead of the law's own x_m.
RunSummary Simulate(const rc::DelayedPlant& nominal, const rc::PlantTruth& truth, const BenchmarkOptions& opt,
                    const rc::AdaptiveConfig& config, const Eigen::MatrixXd& K_x, bool record,
                    const rc::Zoh* ref = nullptr) {
  opt.validate();
  rc::DelayedPlant plant = nominal;
  plant.tau = opt.delay;
  const rc::AdaptiveModel model = rc::CompileAdaptive(config, plant, K_x, opt.dT);
  const Eigen::VectorXd x0 = Eigen::VectorXd::Zero(plant.n());
  rc::AdaptiveState state = rc::MakeState(config, model, x0);
  const rc::DelayedPlantSim sim(plant, truth, opt.dT);
  rc::DelayedPlantSim::State ps = sim.initial_state(x0);
  RunSummary out;
  out.law = config.name;
  const long steps = std::lround(opt.duration / opt.dT);
  Eigen::VectorXd u(1), r(1), r_del(1);
  Eigen::VectorXd x_ref = x0, x_ref_next = x0;
  double u_prev = 0, se = 0, sec = 0, su = 0, sdu = 0;
  if (record) {
    for (auto* v : {&out.series.t, &out.series.alpha, &out.series.alpha_cmd, &out.series.alpha_m, &out.series.q,
                    &out.series.delta_e, &out.series.Lambda_hat})
      v->reserve(steps);
  }
  for (long k = 0; k < steps; ++k) {
    const double t = k * opt.dT;
    r(0) = AlphaCommand(t);
    // reference model (4.33) at t_k, before the update advances it
    const double alpha_m = ref ? x_ref(0) : state.x_m(0);
    rc::Update(config, model, state, ps.x, r, opt.dT, u);
    if (ref) {
      r_del(0) = AlphaCommand(t - opt.delay);  // r(t - tau), 0 before the command starts
      x_ref_next.noalias() = ref->Phi * x_ref;
      x_ref_next.noalias() += ref->Gamma * r_del;
      x_ref = x_ref_next;
    }
    const double e = ps.x(0) - alpha_m;
    se += e * e;
    const double ec = ps.x(0) - r(0);
    sec += ec * ec;
    su += u(0) * u(0);
    const double du = (u(0) - u_prev) / opt.dT;
    sdu += du * du;
    u_prev = u(0);
    out.max_abs_u = std::max(out.max_abs_u, std::abs(u(0)));
    if (record) {
      out.series.t.push_back(t);
      out.series.alpha.push_back(ps.x(0));
      out.series.alpha_cmd.push_back(r(0));
      out.series.alpha_m.push_back(alpha_m);
      out.series.q.push_back(ps.x(1));
      out.series.delta_e.push_back(u(0));
      out.series.Lambda_hat.push_back(state.Lambda_hat(0));
    }
    sim.step(ps, u, r);
    if (!ps.x.allFinite() || ps.x.head(2).cwiseAbs().maxCoeff() > opt.diverge || !u.allFinite()) {
      out.diverged = true;
      break;
    }
  }
  out.e_norm = std::sqrt(se * opt.dT);
  out.e_cmd_norm = std::sqrt(sec * opt.dT);
  out.u_norm = std::sqrt(su * opt.dT);
  out.du_norm = std::sqrt(sdu * opt.dT);
  out.floor_hits = state.floor_hits;
  return out;
}

}  // namespace

RunSummary RunLaw(const Benchmark& bench, const BenchmarkOptions& opt, const rc::AdaptiveConfig& config,
                  const Eigen::MatrixXd& K_x, bool record) {
  return Simulate(bench.nominal, bench.truth, opt, config, K_x, record);
}

RunSummary RunLqrStar(const Benchmark& bench, const BenchmarkOptions& opt, bool record) {
  // LQR* knows the uncertainty: simulate its design on the true plant as "nominal".
  rc::DelayedPlant truth_plant = bench.nominal;
  truth_plant.B = bench.nominal.B * bench.truth.Lambda;
  truth_plant.A = bench.nominal.A + truth_plant.B * bench.truth.K_pert;
  rc::PlantTruth exact{Eigen::MatrixXd::Identity(1, 1), Eigen::MatrixXd::Zero(1, 3)};
  rc::AdaptiveConfig c = rc::Table41Config(rc::Law::Baseline);
  c.name = "LQR*";
  // e_LQR* of (4.80): against LQR*'s own closed loop (Own: its law's x_m, A + B K* with
  // r(t - tau)), or against the nominal reference model (4.33) the adaptive laws' e uses.
  if (opt.lqr_error == LqrError::Own) return Simulate(truth_plant, exact, opt, c, bench.lqr_star.K_x, record);
  const rc::Zoh ref = rc::DiscretizeZoh(bench.lqr.A_m, bench.nominal.B_c, opt.dT);
  return Simulate(truth_plant, exact, opt, c, bench.lqr_star.K_x, record, &ref);
}

std::pair<Eigen::RowVectorXd, Eigen::RowVectorXd> LqrRoundingRange() {
  Eigen::RowVectorXd lo = Eigen::RowVectorXd::Constant(3, 1e300), hi = Eigen::RowVectorXd::Constant(3, -1e300);
  const double base[6] = {-1.0189, 0.9051, 0.8223, -1.0774, -0.0022, -0.1756};
  for (int mask = 0; mask < 64; ++mask) {
    double v[6];
    for (int i = 0; i < 6; ++i) v[i] = base[i] + ((mask >> i) & 1 ? 5e-5 : -5e-5);
    Eigen::MatrixXd A_p(2, 2), B_p(2, 1), C_p(1, 2);
    A_p << v[0], v[1], v[2], v[3];
    B_p << v[4], v[5];
    C_p << 1.0, 0.0;
    const auto P = rc::AugmentOutputIntegral(A_p, B_p, C_p, 0.0);
    const auto d = rc::Lqr(P.A, P.B, Eigen::Vector3d(0, 0, 100).asDiagonal(), Eigen::MatrixXd::Identity(1, 1));
    lo = lo.cwiseMin(d.K_x.row(0));
    hi = hi.cwiseMax(d.K_x.row(0));
  }
  return {lo, hi};
}

double CriticalDelay(bool lqr_star, double step, double max_delay, double duration) {
  for (long i = 0; i * step <= max_delay + 1e-12; ++i) {
    BenchmarkOptions opt;
    opt.dT = step < 0.01 ? step : 0.01;
    opt.delay = std::round(i * step / opt.dT) * opt.dT;
    opt.duration = duration;
    opt.diverge = 0.5;
    const Benchmark b = MakeBenchmark(opt.delay);
    const RunSummary r =
        lqr_star ? RunLqrStar(b, opt) : RunLaw(b, opt, rc::Table41Config(rc::Law::Baseline), b.lqr.K_x);
    if (r.diverged) return opt.delay;
  }
  return -1.0;
}

Normalised Normalise(const RunSummary& run, const RunSummary& ref) {
  Normalised n;
  n.e = run.e_norm / ref.e_norm;
  n.u = run.u_norm / ref.u_norm;
  n.du = run.du_norm / ref.du_norm;
  n.J = (n.e * n.e + n.u * n.u + n.du * n.du) / 3.0;  // (4.79)
  return n;
}

std::vector<std::string> FreeParameters(rc::Law law) {
  const rc::AdaptiveConfig c = rc::Table41Config(law);
  std::vector<std::string> p;
  if (!c.features.direct) return p;
  p = {"gamma_theta", "gamma_Lambda"};
  if (c.features.posicast) {
    p.push_back("gamma_past");
    p.push_back("gamma_past_r");
  }
  if (c.features.indirect) {
    p.push_back("gamma_c");
    p.push_back("lambda_f");
  }
  if (c.features.bgf) {
    p.push_back("rho_0");
    p.push_back("gamma_0_margin");
  }
  return p;
}

std::pair<double, double> ParameterBounds(const std::string& name) {
  // log10 bounds.
  if (name == "gamma_theta") return {-2.0, 8.0};
  if (name == "gamma_Lambda") return {-4.0, 6.0};
  if (name == "gamma_past") return {-4.0, 6.0};
  if (name == "gamma_past_r") return {-4.0, 8.0};
  if (name == "gamma_c") return {-4.0, 4.0};
  if (name == "lambda_f") return {-1.0, 2.0};            // 0.1 .. 100 1/s
  if (name == "rho_0") return {-3.0, std::log10(40.0)};  // rho_0 dT < 0.5 at dT = 0.01
  if (name == "gamma_0_margin") return {-2.0, 3.0};      // gamma_0 = ||Gamma(0)||_F (1 + margin)
  throw std::invalid_argument("unknown parameter " + name);
}

std::map<std::string, double> DefaultParameters(rc::Law law) {
  std::map<std::string, double> d;
  for (const auto& n : FreeParameters(law)) {
    if (n == "gamma_theta") d[n] = 1e3;
    if (n == "gamma_Lambda") d[n] = 1.0;
    if (n == "gamma_past") d[n] = 1.0;
    if (n == "gamma_past_r") d[n] = 1e3;
    if (n == "gamma_c") d[n] = 1.0;
    if (n == "lambda_f") d[n] = 10.0;
    if (n == "rho_0") d[n] = 1.0;
    if (n == "gamma_0_margin") d[n] = 1.0;
  }
  return d;
}

namespace {
rc::AdaptiveConfig ResolveGamma0(rc::AdaptiveConfig c, const Benchmark& bench, const BenchmarkOptions& opt);
}  // namespace

rc::AdaptiveConfig MakeConfig(rc::Law law, const std::map<std::string, double>& params, const Benchmark& bench,
                              const BenchmarkOptions& opt) {
  rc::AdaptiveConfig c = rc::Table41Config(law);
  auto get = [&](const char* n, double def) {
    auto it = params.find(n);
    return it == params.end() ? def : it->second;
  };
  c.gains.gamma_theta = get("gamma_theta", c.gains.gamma_theta);
  c.gains.gamma_Lambda = get("gamma_Lambda", c.gains.gamma_Lambda);
  c.gains.gamma_past = get("gamma_past", c.gains.gamma_past);
  c.gains.gamma_past_r = get("gamma_past_r", c.gains.gamma_past_r);
  c.gains.gamma_c = get("gamma_c", c.gains.gamma_c);
  c.gains.lambda_f = get("lambda_f", c.gains.lambda_f);
  c.forgetting.rho_0 = get("rho_0", c.forgetting.rho_0);
  c.forgetting.forgetting_norm = opt.forgetting_norm;    // (4.50)'s norm
  c.features.delayed_regressor = opt.delayed_regressor;  // (4.35)'s t - tau for MRAC, CMRAC, BGF
  c.forgetting.gamma_0 = get("gamma_0_margin", 1.0);     // resolved against ||Gamma(0)|| below
  return ResolveGamma0(c, bench, opt);
}

namespace {
// gamma_0 = ||Gamma(0)|| (1 + margin): Gamma(0) = blockdiag(gamma_Lambda, Gamma_theta), in the
// norm the law's (4.50) uses (c.forgetting_norm).
rc::AdaptiveConfig ResolveGamma0(rc::AdaptiveConfig c, const Benchmark& bench, const BenchmarkOptions& opt) {
  if (!c.features.bgf) return c;
  const double margin = c.forgetting.gamma_0;
  rc::DelayedPlant plant = bench.nominal;
  plant.tau = opt.delay;
  c.forgetting.gamma_0 = 1e300;
  const rc::AdaptiveModel M = rc::CompileAdaptive(c, plant, bench.lqr.K_x, opt.dT);
  const double g0 = rc::InitialGainNorm(c, M);
  c.forgetting.gamma_0 = g0 * (1.0 + margin);
  return c;
}
}  // namespace

namespace {

// What the tuner's objective needs, passed through NLopt's void*.
struct TuneContext {
  const std::vector<std::string>* names;
  rc::Law law;
  const Benchmark* bench;
  const BenchmarkOptions* opt;
  const RunSummary* ref;
  const TuneOptions* topt;
  int evals = 0;
  double best = std::numeric_limits<double>::infinity();
};

// J (4.79) of the law at a point in log10; 1e6 for a diverged or failed run.
double TuneObjective(unsigned n, const double* v, double*, void* data) {
  TuneContext& c = *static_cast<TuneContext*>(data);
  const std::map<std::string, double> p = FromLog10(*c.names, v, n);
  double J;
  try {
    const auto cfg = MakeConfig(c.law, p, *c.bench, *c.opt);
    const RunSummary r = RunLaw(*c.bench, *c.opt, cfg, c.bench->lqr.K_x);
    J = r.diverged ? 1e6 : Normalise(r, *c.ref).J;
    if (!std::isfinite(J)) J = 1e6;
  } catch (const std::exception&) {
    J = 1e6;
  }
  ++c.evals;
  c.best = std::min(c.best, J);
  if (c.topt->verbose && c.evals % 10 == 0)
    std::cerr << "  tune " << rc::LawName(c.law) << " tau=" << c.opt->delay << " eval " << c.evals << "/"
              << c.topt->budget << " best J = " << c.best << "\n";
  return J;
}

}  // namespace

TuneResult Tune(rc::Law law, const Benchmark& bench, const BenchmarkOptions& opt, const RunSummary& lqr_star,
                const TuneOptions& topt) {
  const auto names = FreeParameters(law);
  TuneResult res;
  const auto t0 = std::chrono::steady_clock::now();
  if (names.empty()) return res;
  const auto start = DefaultParameters(law);
  const LogBox box = MakeLogBox(names, start, start);
  TuneContext ctx{&names, law, &bench, &opt, &lqr_star, &topt};
  // Restarts from a fixed list of start points (gamma_theta shifted by whole
  // decades) until the evaluation budget is spent; the best point wins.
  const double kShifts[] = {0.0, 2.0, -2.0, 3.0, 1.0, -1.0, 4.0};
  std::vector<double> best_x = box.x;
  double best_f = std::numeric_limits<double>::infinity();
  for (int s = 0; ctx.evals < topt.budget; ++s) {
    std::vector<double> xs = box.x;
    xs[0] = std::clamp(box.x[0] + kShifts[s % 7] + (s / 7) * 0.5, box.lb[0], box.ub[0]);
    nlopt::opt o(nlopt::LN_BOBYQA, static_cast<unsigned>(names.size()));
    ConfigureBobyqa(o, box, TuneObjective, &ctx, topt.budget - ctx.evals);
    double f = 0;
    try {
      o.optimize(xs, f);
    } catch (const std::exception&) {
      // roundoff / failure: keep what NLopt reports
    }
    f = o.last_optimum_value();
    if (f < best_f) {
      best_f = f;
      best_x = xs;
    }
    if (o.get_numevals() == 0) break;
  }
  res.params = FromLog10(names, best_x.data(), names.size());
  res.J = best_f;
  res.evaluations = ctx.evals;
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

std::string TunedJson(const TunedSet& set, const BenchmarkOptions& opt, int budget) {
  nlohmann::json j;
  j["delay"] = opt.delay;
  j["dT"] = opt.dT;
  j["duration"] = opt.duration;
  j["budget"] = budget;
  j["optimizer"] = "NLopt LN_BOBYQA on log10 parameters";
  j["readings"]["forgetting_norm"] = rc::ForgettingNormName(opt.forgetting_norm);
  j["readings"]["delayed_regressor"] = opt.delayed_regressor;
  j["readings"]["lqr_error"] = LqrErrorName(opt.lqr_error);
  for (const auto& [law, params] : set) j["laws"][law] = params;
  return j.dump(2) + "\n";
}

TunedSet ReadTuned(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot read tuned-parameter file " + path);
  // A tuned file is a few hundred bytes a law; past 1 MiB (a scenario's
  // limit) it is not one, and is not read further.
  constexpr std::streamsize kMaxBytes = 1 << 20;
  std::string text(static_cast<size_t>(kMaxBytes) + 1, '\0');
  f.read(text.data(), kMaxBytes + 1);
  text.resize(static_cast<size_t>(f.gcount()));
  if (static_cast<std::streamsize>(text.size()) > kMaxBytes)
    throw std::runtime_error(path + ": more than 1 MiB: not a tuned-parameter file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    throw std::runtime_error(path + ": " + e.what());
  }
  TunedSet s;
  if (!j.is_object() || !j.contains("laws")) throw std::runtime_error(path + ": missing \"laws\"");
  if (!j["laws"].is_object()) throw std::runtime_error(path + ": laws: expected an object of laws");
  // Every law a known one, every parameter one it has, every value a gain (> 0).
  for (auto it = j["laws"].begin(); it != j["laws"].end(); ++it) {
    const std::string at = path + ": laws." + it.key();
    const rc::Law law = [&] {
      try {
        return rc::LawFromName(it.key());
      } catch (const std::exception& e) {
        throw std::runtime_error(at + ": " + e.what());
      }
    }();
    if (!it.value().is_object()) throw std::runtime_error(at + ": expected an object of parameters");
    const std::vector<std::string> known = FreeParameters(law);
    std::map<std::string, double>& params = s[it.key()];
    for (auto p = it.value().begin(); p != it.value().end(); ++p) {
      if (std::find(known.begin(), known.end(), p.key()) == known.end()) {
        std::string names;
        for (const std::string& n : known) names += (names.empty() ? "" : ", ") + n;
        throw std::runtime_error(at + "." + p.key() + ": not a parameter of " + it.key() +
                                 (names.empty() ? " (it has none)" : " (it has " + names + ")"));
      }
      if (!p.value().is_number() || !(p.value().get<double>() > 0) || !std::isfinite(p.value().get<double>()))
        throw std::runtime_error(at + "." + p.key() + ": expected a number > 0, got " + p.value().dump().substr(0, 40));
      params[p.key()] = p.value().get<double>();
    }
  }
  return s;
}

std::string TunedMismatch(const std::string& path, const BenchmarkOptions& opt) {
  std::ifstream f(path);
  nlohmann::json j;
  try {
    f >> j;
  } catch (const std::exception&) {
    return path + " is not valid JSON";
  }
  std::ostringstream os;
  auto check = [&](const char* key, double want) {
    if (!j.contains(key) || !j[key].is_number()) {
      os << " " << key << " missing;";
    } else if (std::abs(j[key].get<double>() - want) > 1e-9 * std::max(1.0, std::abs(want))) {
      os << " " << key << " " << j[key].get<double>() << " (running " << want << ");";
    }
  };
  check("delay", opt.delay);
  check("dT", opt.dT);
  check("duration", opt.duration);
  // Files from before the readings were recorded were tuned with Frobenius, u(t), Own.
  const nlohmann::json rd = j.contains("readings") ? j["readings"] : nlohmann::json::object();
  auto reading = [&](const char* key, const std::string& old_value, const std::string& want) {
    std::string have = old_value;
    if (rd.contains(key))
      have = rd[key].is_boolean() ? (rd[key].get<bool>() ? "true" : "false") : rd[key].get<std::string>();
    if (have != want) os << " " << key << " " << have << " (running " << want << ");";
  };
  reading("forgetting_norm", "frobenius", rc::ForgettingNormName(opt.forgetting_norm));
  reading("delayed_regressor", "false", opt.delayed_regressor ? "true" : "false");
  reading("lqr_error", "own", LqrErrorName(opt.lqr_error));
  const std::string m = os.str();
  return m.empty() ? m : path + " was tuned with a different setup:" + m;
}

}  // namespace raven::f16
