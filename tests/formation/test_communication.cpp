// The circle outer loop under limited communication.
#include "formation/communication.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace raven::formation {
namespace {

constexpr double kPi = M_PI;

Eigen::Vector3d OnCircle(const CircleConfig& c, double phase, double radius = -1.0) {
  const double r = radius > 0.0 ? radius : c.radius_m;
  return {r * std::cos(phase), r * std::sin(phase), c.height_m};
}

// Vehicles at slot phases + omega eta, each shifted by offsets[i] [rad].
std::vector<Eigen::Vector3d> Around(const CircleConfig& c, const Eigen::VectorXd& slot_phase, double eta,
                                    const std::vector<double>& offsets = {}) {
  std::vector<Eigen::Vector3d> p;
  for (int i = 0; i < c.N; ++i)
    p.push_back(OnCircle(c, c.omega_radps * eta + slot_phase[i] + (offsets.empty() ? 0.0 : offsets[i])));
  return p;
}

Eigen::VectorXd EqualSlots(int N) {
  Eigen::VectorXd ph(N);
  for (int i = 0; i < N; ++i) ph[i] = 2 * kPi * i / N;
  return ph;
}

std::size_t Pair(int N, int receiver, int sender) { return static_cast<std::size_t>(receiver * N + sender); }

// The key property: all-to-all links with no delay and no drop are the
// centralised law, bit for bit, every vehicle's own law agreeing with it.
TEST(CommAllToAll, IsTheCentralisedLawBitForBit) {
  struct Variant {
    const char* name;
    bool use_slots;
    CircleSlots slots;
  };
  std::vector<Variant> variants;
  variants.push_back({"no slots", false, {}});
  variants.push_back({"default slots", true, {}});
  CircleSlots custom;
  custom.phase_rad = Eigen::Vector4d(0.0, 1.3, 2.9, 4.4);
  custom.radius_m = Eigen::Vector4d(1.5, 1.2, 1.8, 1.5);
  variants.push_back({"custom phases", true, custom});
  CircleSlots inactive;
  inactive.active = {1, 1, 0, 1};
  variants.push_back({"an inactive vehicle", true, inactive});
  CircleSlots slow;
  slow.rate = 0.5;
  variants.push_back({"rate 0.5", true, slow});
  CircleSlots all = custom;
  all.active = {1, 0, 1, 1};
  all.rate = 0.5;
  variants.push_back({"all three", true, all});
  CircleSlots moving = custom;  // slots being moved by a mission manager
  moving.phase_rate_radps = Eigen::Vector4d(0.0, 0.05, -0.02, 0.0);
  moving.radius_rate_mps = Eigen::Vector4d(0.0, 0.0, 0.3, 0.0);
  variants.push_back({"moving slots", true, moving});

  const CommConfig comm;  // all-to-all
  ASSERT_TRUE(IsAllToAll(comm));
  for (const Variant& var : variants)
    for (bool adaptive : {true, false})
      for (BiasSource src : {BiasSource::kSlotOffsets, BiasSource::kRelativeOffsets, BiasSource::kFormationErrors}) {
        SCOPED_TRACE(std::string(var.name) + (adaptive ? " adaptive" : " baseline") + " source " +
                     std::to_string(static_cast<int>(src)));
        CircleConfig c;
        c.adaptive = adaptive;
        c.bias_source = src;
        c.Q = Eigen::Vector4d(1.0, 0.5, 2.0, 1.0);
        const CircleSlots* sl = var.use_slots ? &var.slots : nullptr;
        const Eigen::VectorXd ph = var.slots.phase_rad.size() ? var.slots.phase_rad : EqualSlots(c.N);
        CircleState central = MakeCircleState(c, 0.4);
        CommState st = MakeCommState(c, comm, 0.4);
        std::mt19937_64 rng(7);
        double g_max = 0.0, bias_max = 0.0;
        for (int k = 0; k < 300; ++k) {
          const double t = 0.4 + 0.01 * k;
          // Perturbed: one vehicle drifting back, one oscillating; the whole
          // formation slower than its slots, and crossing the seam.
          const auto p = Around(c, ph, 0.9 * t + 5.5, {0.3 * std::sin(t), -0.25 * t, 0.1, 0.05 * std::cos(3 * t)});
          const CircleOutput a = Step(c, central, p, t, 0.01, sl);
          const CommOutput b = StepLimited(c, comm, st, p, t, 0.01, rng, sl);
          ASSERT_EQ(a.theta_bias, b.law.theta_bias) << k;
          ASSERT_EQ(a.theta_bias_raw, b.law.theta_bias_raw) << k;
          ASSERT_EQ(a.cost, b.law.cost) << k;
          ASSERT_EQ(a.g, b.law.g) << k;
          ASSERT_EQ(a.eta, b.law.eta) << k;
          for (int i = 0; i < c.N; ++i) {
            ASSERT_EQ(a.theta_cmd[i], b.law.theta_cmd[i]) << k << " vehicle " << i;
            ASSERT_EQ(a.theta[i], b.law.theta[i]) << k << " vehicle " << i;
            ASSERT_EQ(a.e_form[i], b.law.e_form[i]) << k << " vehicle " << i;
            ASSERT_EQ(a.e_track[i], b.law.e_track[i]) << k << " vehicle " << i;
            const Waypoint &wa = a.waypoints[i], &wb = b.law.waypoints[i];
            ASSERT_EQ(wa.x_m, wb.x_m) << k << " vehicle " << i;
            ASSERT_EQ(wa.y_m, wb.y_m) << k << " vehicle " << i;
            ASSERT_EQ(wa.z_m, wb.z_m) << k << " vehicle " << i;
            ASSERT_EQ(wa.psi_rad, wb.psi_rad) << k << " vehicle " << i;
            ASSERT_EQ(wa.vx_mps, wb.vx_mps) << k << " vehicle " << i;
            ASSERT_EQ(wa.vy_mps, wb.vy_mps) << k << " vehicle " << i;
            // Every vehicle's own law agrees with the formation's.
            ASSERT_EQ(a.eta, b.eta[i]) << k << " vehicle " << i;
            ASSERT_EQ(a.theta_bias, b.bias[i]) << k << " vehicle " << i;
            ASSERT_EQ(a.g, b.g[i]) << k << " vehicle " << i;
            ASSERT_EQ(a.cost, b.cost[i]) << k << " vehicle " << i;
            ASSERT_EQ(central.eta, st.vehicle[i].eta) << k << " vehicle " << i;
            ASSERT_EQ(central.theta_bias, st.vehicle[i].theta_bias) << k << " vehicle " << i;
            ASSERT_EQ(central.lag_s, st.vehicle[i].lag_s) << k << " vehicle " << i;
            ASSERT_EQ(b.max_age_s[i], 0.0);
          }
          g_max = std::max(g_max, a.g);
          bias_max = std::max(bias_max, std::abs(a.theta_bias));
        }
        // The run exercised the law: the slowdown and (but for the literal
        // source's symmetric cases and the baseline) the bias acted.
        if (adaptive) {
          EXPECT_GT(g_max, 0.5);
          EXPECT_GT(bias_max, 0.01);
        }
      }
}

TEST(CommDrops, AZeroDropRateDrawsNoRandomNumbers) {
  CircleConfig c;
  for (CommGraph graph : {CommGraph::kAll, CommGraph::kRing, CommGraph::kRange}) {
    CommConfig comm;
    comm.graph = graph;
    comm.range_m = 2.5;
    comm.delay_s = 0.05;
    CommState st = MakeCommState(c, comm);
    std::mt19937_64 rng(11);
    const std::mt19937_64 untouched = rng;
    for (int k = 0; k < 50; ++k) StepLimited(c, comm, st, Around(c, EqualSlots(c.N), 0.01 * k), 0.01 * k, 0.01, rng);
    EXPECT_GT(st.sent, 0u);
    EXPECT_EQ(st.dropped, 0u);
    EXPECT_TRUE(rng == untouched) << static_cast<int>(graph);
    // One draw per message once there is a drop rate.
    comm.drop_rate = 0.1;
    StepLimited(c, comm, st, Around(c, EqualSlots(c.N), 0.5), 0.5, 0.01, rng);
    EXPECT_FALSE(rng == untouched);
  }
}

TEST(CommRing, AVehicleHearsExactlyItsTwoActiveNeighbours) {
  CircleConfig c;
  c.N = 6;
  CommConfig comm;
  comm.graph = CommGraph::kRing;
  CommState st = MakeCommState(c, comm);
  std::mt19937_64 rng(1);
  const auto p = Around(c, EqualSlots(c.N), 0.0);
  CommOutput o = StepLimited(c, comm, st, p, 0.0, 0.01, rng);
  for (int i = 0; i < c.N; ++i) {
    EXPECT_EQ(o.heard[i], 2) << i;
    for (int j = 0; j < c.N; ++j) {
      const bool neighbour = j == (i + 1) % c.N || j == (i + c.N - 1) % c.N;
      EXPECT_EQ(o.known(i, j), neighbour || j == i ? 1 : 0) << i << " " << j;
    }
  }

  // Vehicle 2 inactive: the ring closes over it (1 and 3 are neighbours),
  // nobody listens to it, and it hears the active vehicles either side of its slot.
  CircleSlots sl;
  sl.active = {1, 1, 0, 1, 1, 1};
  CommState s2 = MakeCommState(c, comm);
  o = StepLimited(c, comm, s2, p, 0.0, 0.01, rng, &sl);
  const std::vector<std::vector<int>> expected = {{5, 0, 1}, {0, 1, 3}, {1, 3}, {1, 3, 4}, {3, 4, 5}, {4, 5, 0}};
  for (int i = 0; i < c.N; ++i) {
    EXPECT_EQ(o.heard[i], 2) << i;
    for (int j = 0; j < c.N; ++j) {
      const bool in = std::find(expected[i].begin(), expected[i].end(), j) != expected[i].end();
      EXPECT_EQ(o.known(i, j), in ? 1 : 0) << i << " " << j;
    }
  }
  // Nothing in flight to or from anyone but the links: 6 receivers x 2.
  EXPECT_EQ(s2.sent, 12u);
  for (int i = 0; i < c.N; ++i) EXPECT_FALSE(s2.has_latest[Pair(c.N, i, 2)]) << i;
}

TEST(CommRange, PairsBeyondTheRangeAreNotHeardAndALoneVehicleFliesItsSlot) {
  CircleConfig c;  // N = 4, r = 1.5: neighbours 2.12 m apart, opposite 3 m
  c.bias_source = BiasSource::kRelativeOffsets;
  auto p = Around(c, EqualSlots(c.N), 0.0, {0.1, 0.0, 0.0, 0.0});
  p[0] = OnCircle(c, 0.1, 6.0);  // vehicle 0 far out on its (offset) phase
  CommConfig comm;
  comm.graph = CommGraph::kRange;
  comm.range_m = (p[1] - p[2]).norm();  // inclusive: exactly the neighbours' distance
  CommState st = MakeCommState(c, comm, 0.0);
  std::mt19937_64 rng(3);
  const CommOutput o = StepLimited(c, comm, st, p, 0.0, 0.01, rng);
  for (int i = 0; i < c.N; ++i)
    for (int j = 0; j < c.N; ++j) {
      const bool heard = i == j || (i != 0 && j != 0 && (p[i] - p[j]).norm() <= comm.range_m);
      EXPECT_EQ(o.known(i, j), heard ? 1 : 0) << i << " " << j;
    }
  EXPECT_EQ(o.known(1, 2), 1);  // at exactly the range
  EXPECT_EQ(o.known(1, 3), 0);  // opposite, 3 m
  EXPECT_EQ(o.heard[0], 0);
  EXPECT_EQ(o.heard[2], 2);
  EXPECT_EQ(o.max_age_s[0], 0.0);
  // Alone, vehicle 0's relative offset is its own: no bias, its slot, and g
  // from its own tracking error.
  EXPECT_EQ(o.bias[0], 0.0);
  EXPECT_NEAR(o.law.theta_cmd[0], 0.0, 1e-15);
  EXPECT_NEAR(o.cost[0], 0.1 * 0.1, 1e-12);
  EXPECT_NEAR(o.g[0], Sigmoid(0.01, c.alpha, c.beta), 1e-12);
  EXPECT_NEAR(o.law.waypoints[0].x_m, c.radius_m, 1e-12);
  EXPECT_NEAR(o.law.waypoints[0].y_m, 0.0, 1e-12);
  EXPECT_NEAR(o.law.waypoints[0].vy_mps, c.radius_m * c.omega_radps * (1 - o.g[0]), 1e-12);

  // Just short of the range, the neighbours no longer hear each other.
  CommConfig shorter = comm;
  shorter.range_m = std::nextafter(comm.range_m, 0.0);
  CommState s2 = MakeCommState(c, shorter);
  const CommOutput o2 = StepLimited(c, shorter, s2, p, 0.0, 0.01, rng);
  EXPECT_EQ(o2.known(1, 2), 0);
  EXPECT_EQ(o2.heard.sum(), 0);
}

TEST(CommDelay, AMessageArrivesExactlyDelayLater) {
  CircleConfig c;
  CommConfig comm;
  comm.delay_s = 0.5;
  CommState st = MakeCommState(c, comm);
  std::mt19937_64 rng(5);
  const double dt = 0.125;  // exact in binary: four steps to the delay
  std::vector<Eigen::VectorXd> sent_theta;
  for (int k = 0; k < 10; ++k) {
    const double t = dt * k;
    const auto p = Around(c, EqualSlots(c.N), 0.9 * t, {0.05 * k, 0.0, -0.02 * k, 0.0});
    const CommOutput o = StepLimited(c, comm, st, p, t, dt, rng);
    sent_theta.push_back(o.law.theta);
    for (int i = 0; i < c.N; ++i) {
      if (k < 4) {
        EXPECT_EQ(o.heard[i], 0) << k;
        EXPECT_EQ(o.max_age_s[i], 0.0) << k;
        continue;
      }
      EXPECT_EQ(o.heard[i], c.N - 1) << k;
      EXPECT_EQ(o.max_age_s[i], comm.delay_s) << k;
      for (int j = 0; j < c.N; ++j) {
        if (j == i) continue;
        const CommMessage& m = st.latest[Pair(c.N, i, j)];
        EXPECT_EQ(m.t_sent_s, t - comm.delay_s) << k;
        EXPECT_EQ(m.theta_rad, sent_theta[k - 4][j]) << k;
      }
    }
  }

  // A delay between steps: the first step at or after it.
  comm.delay_s = 0.3;
  CommState s2 = MakeCommState(c, comm);
  for (int k = 0; k < 4; ++k) {
    const CommOutput o = StepLimited(c, comm, s2, Around(c, EqualSlots(c.N), dt * k), dt * k, dt, rng);
    EXPECT_EQ(o.heard[0], k < 3 ? 0 : c.N - 1) << k;
    if (k == 3) {
      EXPECT_EQ(o.max_age_s[0], 3 * dt);
    }
  }
}

TEST(CommDrops, HalfTheMessagesAreLostAtRateHalfAndTheSeedDecides) {
  CircleConfig c;
  CommConfig comm;
  comm.drop_rate = 0.5;
  auto run = [&](std::uint64_t seed, std::vector<double>* cmds) {
    CommState st = MakeCommState(c, comm);
    std::mt19937_64 rng(seed);
    std::uint64_t delivered_now = 0;
    for (int k = 0; k < 500; ++k) {
      const double t = 0.01 * k;
      const auto p = Around(c, EqualSlots(c.N), 0.9 * t, {0.2 * std::sin(t), -0.1 * t, 0.0, 0.0});
      const CommOutput o = StepLimited(c, comm, st, p, t, 0.01, rng);
      for (int i = 0; i < c.N; ++i) {
        cmds->push_back(o.law.theta_cmd[i]);
        for (int j = 0; j < c.N; ++j)
          if (j != i && st.has_latest[Pair(c.N, i, j)] && st.latest[Pair(c.N, i, j)].t_sent_s == t) ++delivered_now;
      }
    }
    // Every message not dropped was delivered (no delay: the same step).
    EXPECT_EQ(st.sent, 500u * 12u);
    EXPECT_EQ(delivered_now, st.sent - st.dropped);
    return st.dropped;
  };
  std::vector<double> a, b;
  const std::uint64_t dropped = run(2026, &a);
  const double n = 6000.0, sigma = std::sqrt(n * 0.5 * 0.5);
  EXPECT_LT(std::abs(static_cast<double>(dropped) - 0.5 * n), 5 * sigma) << dropped;
  EXPECT_EQ(run(2026, &b), dropped);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t k = 0; k < a.size(); ++k) ASSERT_EQ(a[k], b[k]) << k;
}

// One vehicle 0.6 rad behind its slot in a ring of 6: at the first step its
// two neighbours' laws respond; the vehicle opposite, which hears neither
// it nor anyone who does, flies as if nothing had happened. The centralised
// law moves everyone.
TEST(CommRing, OnlyTheNeighboursOfALaggingVehicleRespondAtFirst) {
  CircleConfig c;
  c.N = 6;
  c.bias_source = BiasSource::kRelativeOffsets;
  CommConfig comm;
  comm.graph = CommGraph::kRing;
  std::mt19937_64 rng(9);
  const double eta0 = 2.0;
  const auto calm = Around(c, EqualSlots(c.N), eta0);
  const auto lag = Around(c, EqualSlots(c.N), eta0, {-0.6, 0, 0, 0, 0, 0});
  CommState s_calm = MakeCommState(c, comm, eta0), s_lag = s_calm;
  const CommOutput o_calm = StepLimited(c, comm, s_calm, calm, eta0, 0.01, rng);
  const CommOutput o_lag = StepLimited(c, comm, s_lag, lag, eta0, 0.01, rng);

  for (int far : {2, 3, 4}) {
    EXPECT_EQ(o_lag.bias[far], o_calm.bias[far]) << far;
    EXPECT_EQ(o_lag.g[far], o_calm.g[far]) << far;
    EXPECT_EQ(o_lag.law.theta_cmd[far], o_calm.law.theta_cmd[far]) << far;
    EXPECT_EQ(s_lag.vehicle[far].eta, s_calm.vehicle[far].eta) << far;
  }
  for (int near : {1, 5}) {
    // K = {0, near, far side}: offsets (-0.6, 0, 0), median 0, f = -0.3;
    // vehicle 0, whom the others yield to, keeps its slot (bias_self
    // false): the three tracking errors -0.6, +0.3, +0.3.
    EXPECT_NEAR(o_lag.bias[near], -0.3, 1e-12) << near;
    EXPECT_NEAR(o_lag.cost[near], 0.36 + 2 * 0.09, 1e-12) << near;
    EXPECT_NEAR(o_lag.g[near], Sigmoid(0.54, c.alpha, c.beta), 1e-12) << near;
    EXPECT_GT(o_lag.g[near], o_calm.g[near] + 0.5) << near;
    EXPECT_LT(s_lag.vehicle[near].eta, s_calm.vehicle[near].eta) << near;
  }

  // The centralised law moves the far vehicle's command too.
  CircleState a = MakeCircleState(c, eta0), b = a;
  const CircleOutput ca = Step(c, a, calm, eta0, 0.01), cb = Step(c, b, lag, eta0, 0.01);
  EXPECT_GT(std::abs(Wrap(cb.theta_cmd[3] - ca.theta_cmd[3])), 0.1);
}

// Without consensus the etas of a ring drift apart for good once one
// vehicle lags; with it (the default) they stay together: the formation
// waits for its slowest member, as the centralised law's single eta does.
TEST(CommRing, EtaConsensusKeepsTheRingsClocksTogether) {
  CircleConfig c;
  c.N = 6;
  c.bias_source = BiasSource::kRelativeOffsets;
  auto spread = [&](bool consensus) {
    CommConfig comm;
    comm.graph = CommGraph::kRing;
    comm.eta_consensus = consensus;
    std::mt19937_64 rng(3);
    CommState st = MakeCommState(c, comm, 0.0);
    // Vehicle 0 lags 0.6 rad behind its slot for 5 s, the others on their
    // slots by vehicle 3's clock (the far side), then all back on the slots.
    for (int k = 0; k < 1000; ++k) {
      const double t = 0.01 * k;
      const double eta = st.vehicle[3].eta;
      std::vector<double> off(6, 0.0);
      if (t < 5.0) off[0] = -0.6;
      StepLimited(c, comm, st, Around(c, EqualSlots(6), eta, off), t, 0.01, rng);
    }
    double lo = INFINITY, hi = -INFINITY;
    for (const CircleState& v : st.vehicle) {
      lo = std::min(lo, v.eta);
      hi = std::max(hi, v.eta);
    }
    return hi - lo;
  };
  const double apart = spread(false), together = spread(true);
  EXPECT_GT(apart, 1.0);      // seconds of the mission's clock between vehicles
  EXPECT_LT(together, 0.05);  // a hop per step: within a few steps of each other
}

// A sender not heard from for delay + forget_s is no longer known: its last
// phase would be stale while its slot moves on.
TEST(CommRange, ASenderOutOfRangeIsForgottenAfterForget) {
  CircleConfig c;
  CommConfig comm;
  comm.graph = CommGraph::kRange;
  comm.range_m = 2.2;  // the neighbours (2.12 m) and not the vehicle opposite (3 m)
  comm.forget_s = 0.05;
  std::mt19937_64 rng(1);
  CommState st = MakeCommState(c, comm, 0.0);
  auto pos = Around(c, EqualSlots(4), 0.0);
  CommOutput o = StepLimited(c, comm, st, pos, 0.0, 0.01, rng);
  EXPECT_EQ(o.known(0, 1), 1);
  EXPECT_EQ(o.known(0, 2), 0);
  // Vehicle 1 flies 3 m out of everyone's range: still known for forget_s
  // (its last message), then not.
  pos[1] = Eigen::Vector3d(0.0, 5.0, 1.0);
  int last_known = -1;
  for (int k = 1; k <= 10; ++k) {
    o = StepLimited(c, comm, st, pos, 0.01 * k, 0.01, rng);
    if (o.known(0, 1)) last_known = k;
  }
  EXPECT_EQ(last_known, 5);  // the message of t = 0 is 0.05 s old at k = 5
  EXPECT_EQ(o.heard[0], 1);  // vehicle 3 only
}

TEST(CommBaseline, TheBaselineOuterLoopNeedsNobody) {
  CircleConfig c;
  c.adaptive = false;
  CommConfig comm;
  comm.graph = CommGraph::kRing;
  comm.delay_s = 0.2;
  comm.drop_rate = 0.5;
  CircleSlots sl;
  sl.rate = 0.5;
  CircleState central = MakeCircleState(c);
  CommState st = MakeCommState(c, comm);
  std::mt19937_64 rng(4);
  for (int k = 0; k < 200; ++k) {
    const double t = 0.01 * k;
    if (k == 100) sl.rate = 1.0;
    const auto p = Around(c, EqualSlots(c.N), 0.8 * t, {0.0, -0.3 * t, 0.0, 0.1});
    const CircleOutput a = Step(c, central, p, t, 0.01, &sl);
    const CommOutput b = StepLimited(c, comm, st, p, t, 0.01, rng, &sl);
    for (int i = 0; i < c.N; ++i) {
      ASSERT_EQ(a.theta_cmd[i], b.law.theta_cmd[i]) << k;
      ASSERT_EQ(a.waypoints[i].x_m, b.law.waypoints[i].x_m) << k;
      ASSERT_EQ(a.waypoints[i].vy_mps, b.law.waypoints[i].vy_mps) << k;
      ASSERT_EQ(b.g[i], 0.0);
      ASSERT_EQ(b.bias[i], 0.0);
      ASSERT_EQ(a.eta, b.eta[i]) << k;
    }
  }
  EXPECT_GT(st.dropped, 0u);
}

TEST(CommConfigTest, BadFieldsNameTheField) {
  auto expect_field = [](const CommConfig& comm, const std::string& field) {
    try {
      comm.validate();
      ADD_FAILURE() << "no error for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(field + ":", 0), 0u) << e.what();
    }
  };
  CommConfig ok;
  EXPECT_NO_THROW(ok.validate());
  ok.graph = CommGraph::kRange;  // an infinite range is a valid range
  EXPECT_NO_THROW(ok.validate());
  for (double r : {0.0, -1.0, double(NAN)}) {
    CommConfig b;
    b.graph = CommGraph::kRange;
    b.range_m = r;
    expect_field(b, "comm.range_m");
  }
  for (double d : {-0.01, 10.5, double(NAN), double(INFINITY)}) {
    CommConfig b;
    b.delay_s = d;
    expect_field(b, "comm.delay_s");
  }
  for (double q : {-0.1, 1.0, double(NAN)}) {
    CommConfig b;
    b.drop_rate = q;
    expect_field(b, "comm.drop_rate");
  }
  for (double f : {0.0, -1.0, double(NAN)}) {
    CommConfig b;
    b.forget_s = f;
    expect_field(b, "comm.forget_s");
  }
  CommConfig b;
  b.drop_rate = 2.0;
  EXPECT_THROW(MakeCommState(CircleConfig{}, b), std::invalid_argument);

  CommConfig d;
  EXPECT_TRUE(IsAllToAll(d));
  d.delay_s = 0.01;
  EXPECT_FALSE(IsAllToAll(d));
  d = CommConfig{};
  d.drop_rate = 0.01;
  EXPECT_FALSE(IsAllToAll(d));
  d = CommConfig{};
  d.graph = CommGraph::kRing;
  EXPECT_FALSE(IsAllToAll(d));
}

}  // namespace
}  // namespace raven::formation
