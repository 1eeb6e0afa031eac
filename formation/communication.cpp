#include "formation/communication.h"
#include "formation/internal/circle_law.h"
#include "formation/internal/bad_field.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace raven::formation {

namespace {

constexpr double kDeliverySlack_s = 1e-9;  // a message due now is delivered now despite rounding
constexpr double kMaxDelay_s = 10.0;

using internal::Bad;
using internal::Num;

// [0, 1) from the top 53 bits of one draw: the same figures with any
// standard library (std::uniform_real_distribution's are the library's own).
double Uniform01(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

}  // namespace

void CommConfig::validate() const {
  if (graph != CommGraph::kAll && graph != CommGraph::kRing && graph != CommGraph::kRange)
    Bad("comm.graph", "unknown graph " + std::to_string(static_cast<int>(graph)));
  if (graph == CommGraph::kRange && !(range_m > 0.0)) Bad("comm.range_m", "must be > 0, got " + Num(range_m));
  if (!(delay_s >= 0.0) || !(delay_s <= kMaxDelay_s))
    Bad("comm.delay_s", "must be in [0, " + Num(kMaxDelay_s) + "], got " + Num(delay_s));
  if (!(drop_rate >= 0.0) || !(drop_rate < 1.0)) Bad("comm.drop_rate", "must be in [0, 1), got " + Num(drop_rate));
  if (!(forget_s > 0.0)) Bad("comm.forget_s", "must be > 0, got " + Num(forget_s));
}

const char* CommGraphName(CommGraph g) {
  return g == CommGraph::kAll ? "all" : g == CommGraph::kRing ? "ring" : "range";
}

bool IsAllToAll(const CommConfig& comm) {
  return comm.graph == CommGraph::kAll && comm.delay_s == 0.0 && comm.drop_rate == 0.0;
}

CommState MakeCommState(const CircleConfig& cfg, const CommConfig& comm, double eta0_s) {
  cfg.validate();
  comm.validate();
  CommState st;
  st.N = cfg.N;
  const size_t pairs = static_cast<size_t>(cfg.N) * static_cast<size_t>(cfg.N);
  st.vehicle.assign(static_cast<size_t>(cfg.N), MakeCircleState(cfg, eta0_s));
  st.in_flight.assign(pairs, {});
  st.latest.assign(pairs, {});
  st.has_latest.assign(pairs, 0);
  return st;
}

std::vector<char> CommLinks(const CommConfig& comm, const std::vector<Eigen::Vector3d>& positions_W,
                            const std::vector<char>& active) {
  const int N = static_cast<int>(positions_W.size());
  if (!active.empty() && static_cast<int>(active.size()) != N)
    throw std::invalid_argument("CommLinks: active has " + std::to_string(active.size()) + " entries, positions_W " +
                                std::to_string(N));
  auto on = [&](int i) { return active.empty() || active[i] != 0; };
  std::vector<char> links(static_cast<size_t>(N) * static_cast<size_t>(N), 0);
  for (int i = 0; i < N; ++i) {
    if (comm.graph == CommGraph::kRing) {
      // The nearest active vehicle on either side of i, cyclically.
      for (int step : {-1, 1})
        for (int k = 1; k < N; ++k) {
          const int j = ((i + step * k) % N + N) % N;
          if (on(j)) {
            links[static_cast<size_t>(i * N + j)] = 1;
            break;
          }
        }
      continue;
    }
    for (int j = 0; j < N; ++j) {
      if (j == i || !on(j)) continue;
      if (comm.graph == CommGraph::kAll || (positions_W[i] - positions_W[j]).norm() <= comm.range_m)
        links[static_cast<size_t>(i * N + j)] = 1;
    }
  }
  return links;
}

namespace {

// Sends, sender by sender, receivers in index order (the order of the drop
// draws), each into its pair's queue; then delivers each pair's queue in the
// order sent, every message at least comm.delay_s old.
void SendAndDeliver(const CommConfig& comm, CommState& st, const std::vector<Eigen::Vector3d>& positions_W,
                    const CircleSlots& sl, const Eigen::VectorXd& theta, double t_s, std::mt19937_64& rng) {
  const int N = st.N;
  auto on = [&](int i) { return sl.active.empty() || sl.active[i] != 0; };
  auto pair = [N](int receiver, int sender) { return static_cast<size_t>(receiver * N + sender); };
  const std::vector<char> links = CommLinks(comm, positions_W, sl.active);
  for (int j = 0; j < N; ++j) {
    if (!on(j)) continue;
    for (int i = 0; i < N; ++i) {
      if (!links[pair(i, j)]) continue;
      ++st.sent;
      if (comm.drop_rate > 0.0 && Uniform01(rng) < comm.drop_rate) {
        ++st.dropped;
        continue;
      }
      st.in_flight[pair(i, j)].push_back({theta[j], t_s, st.vehicle[static_cast<size_t>(j)].eta});
    }
  }
  const size_t pairs = static_cast<size_t>(N) * static_cast<size_t>(N);
  for (size_t p = 0; p < pairs; ++p) {
    auto& q = st.in_flight[p];
    while (!q.empty() && t_s >= q.front().t_sent_s + comm.delay_s - kDeliverySlack_s) {
      st.latest[p] = q.front();
      st.has_latest[p] = 1;
      q.pop_front();
    }
  }
}

// eta consensus (header): each vehicle's eta is the least it hears, from
// the etas all vehicles held at this step's sends.
template <typename On, typename Fresh>
void ConsensusEta(CommState& st, const CircleSlots& sl, double t_s, const On& on, const Fresh& fresh) {
  const int N = st.N;
  std::vector<double> eta_now(static_cast<size_t>(N));
  for (int i = 0; i < N; ++i) {
    double e = st.vehicle[static_cast<size_t>(i)].eta;
    for (int j = 0; j < N; ++j) {
      if (j == i || !on(j) || !fresh(i, j)) continue;
      const CommMessage& m = st.latest[static_cast<size_t>(i * N + j)];
      e = std::min(e, m.eta_s + sl.rate * (t_s - m.t_sent_s));
    }
    eta_now[static_cast<size_t>(i)] = e;
  }
  for (int i = 0; i < N; ++i) st.vehicle[static_cast<size_t>(i)].eta = eta_now[static_cast<size_t>(i)];
}

// The formation's figures: e_form from the true phases over the active
// ring, at the reporting vehicle's eta; its scalars.
template <typename On>
void FormationFigures(const CircleConfig& cfg, const CircleSlots& sl, const Eigen::VectorXd& theta, const On& on,
                      CommOutput& out) {
  const int N = cfg.N;
  CircleOutput& law = out.law;
  int rep = 0;
  while (!on(rep)) ++rep;  // slots.validate: at least one is active
  std::vector<char> active(static_cast<size_t>(N));
  for (int i = 0; i < N; ++i) active[i] = on(i);
  law.e_form =
      internal::RingFormErrors(theta, internal::ThetaDes(cfg, sl, out.eta[rep]), active, sl.phase_rad.size() != 0);
  law.theta_bias = out.bias[rep];
  law.theta_bias_raw = out.bias_raw[rep];
  law.cost = out.cost[rep];
  law.g = out.g[rep];
  law.eta = out.eta[rep];
}

}  // namespace

CommOutput StepLimited(const CircleConfig& cfg, const CommConfig& comm, CommState& st,
                       const std::vector<Eigen::Vector3d>& positions_W, double t_s, double dt_s, std::mt19937_64& rng,
                       const CircleSlots* slots) {
  const int N = cfg.N;
  if (static_cast<int>(positions_W.size()) != N)
    throw std::invalid_argument("StepLimited: positions_W has " + std::to_string(positions_W.size()) +
                                " entries, N = " + std::to_string(N));
  const size_t pairs = static_cast<size_t>(N) * static_cast<size_t>(N);
  if (st.N != N || st.vehicle.size() != static_cast<size_t>(N) || st.in_flight.size() != pairs ||
      st.latest.size() != pairs || st.has_latest.size() != pairs)
    throw std::invalid_argument("StepLimited: state is not for N = " + std::to_string(N) +
                                " (make it with MakeCommState)");
  comm.validate();
  static const CircleSlots kAsWritten;
  const CircleSlots& sl = slots ? *slots : kAsWritten;
  if (slots) sl.validate(N);
  auto on = [&](int i) { return sl.active.empty() || sl.active[i] != 0; };
  auto pair = [N](int receiver, int sender) { return static_cast<size_t>(receiver * N + sender); };

  Eigen::VectorXd theta(N);
  for (int i = 0; i < N; ++i) theta[i] = Phase(positions_W[i]);

  SendAndDeliver(comm, st, positions_W, sl, theta, t_s, rng);

  CommOutput out;
  CircleOutput& law = out.law;
  out.eta.resize(N);
  out.bias.resize(N);
  out.bias_raw.resize(N);
  out.cost.resize(N);
  out.g.resize(N);
  out.heard.resize(N);
  out.max_age_s.resize(N);
  out.known = Eigen::MatrixXi::Zero(N, N);
  law.theta = theta;
  law.theta_cmd.resize(N);
  law.e_track.resize(N);
  law.waypoints.resize(N);

  // What receiver i still knows of sender j: its latest message, unless
  // older than the delay plus forget_s.
  auto fresh = [&](int i, int j) {
    return st.has_latest[pair(i, j)] &&
           t_s - st.latest[pair(i, j)].t_sent_s <= comm.delay_s + comm.forget_s + kDeliverySlack_s;
  };
  std::vector<char> known(static_cast<size_t>(N));
  Eigen::VectorXd view_theta(N);
  if (cfg.adaptive && comm.eta_consensus) ConsensusEta(st, sl, t_s, on, fresh);
  for (int i = 0; i < N; ++i) {
    CircleState& s = st.vehicle[static_cast<size_t>(i)];
    if (!cfg.adaptive) s.eta = t_s - s.lag_s;  // baseline: eta = t (less any slowing), as Step
    int heard = 0;
    double max_age = 0.0;
    for (int j = 0; j < N; ++j) {
      if (j == i) {
        known[j] = on(i);
        view_theta[j] = theta[i];
      } else {
        known[j] = on(j) && fresh(i, j);
        view_theta[j] = known[j] ? st.latest[pair(i, j)].theta_rad : 0.0;
        if (known[j]) {
          ++heard;
          max_age = std::max(max_age, t_s - st.latest[pair(i, j)].t_sent_s);
        }
      }
      out.known(i, j) = known[j];
    }
    const double bias_before = s.theta_bias;
    const internal::CircleView v = internal::EvaluateCircle(cfg, sl, view_theta, known, s.eta, s.theta_bias, dt_s);
    s.theta_bias = v.bias;
    const double bias_rate = cfg.bias_velocity && dt_s > 0 ? Wrap(v.bias - bias_before) / dt_s : 0.0;

    out.eta[i] = s.eta;
    out.bias[i] = v.bias;
    out.bias_raw[i] = v.bias_raw;
    out.cost[i] = v.cost;
    out.g[i] = v.g;
    out.heard[i] = heard;
    out.max_age_s[i] = max_age;
    law.theta_cmd[i] = v.theta_cmd[i];
    law.e_track[i] = Wrap(theta[i] - law.theta_cmd[i]);

    // Waypoint (6.8) with the slot's feed-forward velocity, as Step.
    law.waypoints[static_cast<size_t>(i)] =
        SlotWaypoint(cfg, sl, i, law.theta_cmd[i], v.g, i == v.unbiased ? 0.0 : bias_rate);

    s.eta += sl.rate * (1.0 - v.g) * dt_s;  // (6.12)
    if (!cfg.adaptive) s.lag_s += (1.0 - sl.rate) * dt_s;
  }

  FormationFigures(cfg, sl, theta, on, out);
  return out;
}

}  // namespace raven::formation
