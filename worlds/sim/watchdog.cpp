#include "worlds/sim/watchdog.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <type_traits>

namespace raven::worlds {
namespace {

// Records the first bad entry of a vector or matrix as name(i) / name(i,j).
// The names are C strings: a std::string is built only for a fault, never
// for the check itself (this runs for every vehicle after every physics step).
struct Checker {
  std::optional<Fault>& out;
  int vehicle;
  const std::string& name;
  double t_s;
  long long step;

  static bool bad(double v, double bound) { return !std::isfinite(v) || std::abs(v) > bound; }
  // True when no entry of p[0..n) is bad: |v| <= bound and finite for all
  // of them (NaN fails the comparison, an infinity fails the DBL_MAX clamp),
  // without a branch per entry. It decides exactly as bad() does, so the
  // per-entry search below runs only to name a fault.
  static bool all_good(const double* p, Eigen::Index n, double bound) {
    const double lim = std::min(bound, std::numeric_limits<double>::max());
    bool ok = true;
    for (Eigen::Index i = 0; i < n; ++i) ok &= (std::abs(p[i]) <= lim);
    return ok;
  }
  void hit(const std::string& variable, double v, double bound) const {
    Fault f;
    f.vehicle = vehicle;
    f.vehicle_name = name;
    f.variable = variable;
    f.value = v;
    f.bound = std::isfinite(v) ? bound : INFINITY;
    f.t_s = t_s;
    f.step = step;
    out = f;
  }
  // Named entries (x, y, z or T1..T4).
  template <typename Vec>
  bool named(const char* what, const Vec& v, const char* const* names, double bound) const {
    if (all_good(v.data(), v.size(), bound)) return false;  // contiguous fixed-size vectors
    for (int i = 0; i < v.size(); ++i)
      if (bad(v[i], bound)) {
        hit(std::string(what) + "." + names[i], v[i], bound);
        return true;
      }
    return false;
  }
  // Any dense Eigen object (a vector is read in place, not copied into a MatrixXd).
  template <typename Mat>
  bool matrix(const char* what, const Mat& m, double bound) const {
    static_assert(!(Mat::Flags & Eigen::RowMajorBit), "column-major storage: data() in (r, c) order below");
    if (all_good(m.data(), m.size(), bound)) return false;  // contiguous: data() holds every entry
    for (Eigen::Index c = 0; c < m.cols(); ++c)
      for (Eigen::Index r = 0; r < m.rows(); ++r)
        if (bad(m(r, c), bound)) {
          hit(what + (m.cols() == 1 ? "(" + std::to_string(r) + ")"
                                    : "(" + std::to_string(r) + "," + std::to_string(c) + ")"),
              m(r, c), bound);
          return true;
        }
    return false;
  }
};

const char* const kXyz[] = {"x", "y", "z"};
const char* const kXyzw[] = {"x", "y", "z", "w"};
const char* const kRotors[] = {"T1", "T2", "T3", "T4"};
const char* const kOutputs[] = {"U1", "U2", "U3", "U4"};
const char* const kCommand[] = {"x", "y", "z", "yaw"};

// Every vector the watchdog reads, with its bound, in the order a fault is
// named: the body and rotors, then the law's state (so that a diverged law
// is named by the parameter that diverged), then the output (hover_pd's
// too) and the command. check(what, x, entry names, bound) returns true to
// stop; the entry names are for fixed-size vectors, null for the law's.
template <typename Check>
void ForEachChecked(const VehicleReading& v, const WatchBounds& b, Check&& check) {
  const engine::BodyState& s = v.body;
  const vehicles::RotorSetState& r = v.rotors;
  if (check("position", s.p_WB, kXyz, b.position_m) || check("velocity", s.v_WB_W, kXyz, b.velocity_mps) ||
      check("angular_velocity", s.w_WB_W, kXyz, b.rate_radps) || check("attitude", s.q_WB.coeffs(), kXyzw, 1.5) ||
      check("rotor_thrust", r.thrust_N, kRotors, b.thrust_N) ||
      check("rotor_speed", r.speed_radps, kRotors, 10.0 * b.thrust_N) ||
      (!v.outputs_known_good && check("rotor_command", v.rotor_command, kRotors, b.thrust_N)))
    return;
  if (const vehicles::InnerLoopState* ls = v.inner) {
    const control::AdaptiveState& a = ls->law;
    const double p = b.parameter;
    const char* const* none = nullptr;
    if (check("controller.theta_hat", a.theta_hat, none, p) || check("controller.Lambda_hat", a.Lambda_hat, none, p) ||
        check("controller.x_m", a.x_m, none, p) || check("controller.Gamma", a.Gamma, none, p) ||
        check("controller.x_f", a.x_f, none, p) || check("controller.u_f", a.u_f, none, p) ||
        check("controller.r_f", a.r_f, none, p) || check("controller.phi_f", a.phi_f, none, p) ||
        check("controller.x", ls->x, none, p) || check("controller.u", ls->u, none, p))
      return;
  }
  (!v.outputs_known_good && check("control_output", v.control_output, kOutputs, 4.0 * b.thrust_N)) ||
      check("command", v.command, kCommand, b.position_m);
}

}  // namespace

std::string Fault::describe() const {
  char buf[160];
  std::snprintf(buf, sizeof buf, " at t = %.4f s (step %lld)", t_s, step);
  std::string s = "vehicle " + vehicle_name + ": " + variable + " = " + NumberJson(value).dump();
  if (std::isfinite(value)) {
    char b[64];
    std::snprintf(b, sizeof b, " beyond the bound %g", bound);
    s += b;
  }
  return s + buf;
}

std::optional<Fault> CheckVehicle(int index, const std::string& name, const VehicleReading& v, double t_s,
                                  long long step, const WatchBounds& b) {
  // First whether every number is good: each check's own first line
  // (all_good) over the same list, with no branch between them. A good
  // reading (every step of every flight) costs that one pass; only a reading
  // a check will report is searched for the entry to name.
  bool good = true;
  ForEachChecked(v, b, [&](const char*, const auto& x, const char* const*, double bound) {
    good &= Checker::all_good(x.data(), x.size(), bound);
    return false;
  });
  if (good) return std::nullopt;
  std::optional<Fault> out;
  const Checker c{out, index, name, t_s, step};
  ForEachChecked(v, b, [&](const char* what, const auto& x, const char* const* names, double bound) {
    using X = std::decay_t<decltype(x)>;
    if constexpr (X::SizeAtCompileTime != Eigen::Dynamic)
      return c.named(what, x, names, bound);
    else
      return c.matrix(what, x, bound);
  });
  return out;
}

nlohmann::json NumberJson(double v) {
  if (std::isfinite(v)) return v;
  return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
}

}  // namespace raven::worlds
