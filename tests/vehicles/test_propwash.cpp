// Prop-wash: round-jet wake of a rotor and the thrust it costs a lower rotor.
#include "vehicles/propwash.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

namespace raven::vehicles {
namespace {

constexpr double kArm = 0.23, kR = 0.14, kHoverT = 0.5 * 9.81 / 4;  // one rotor at hover [N]

// A level "+" quadrotor's four rotor disks at centre c (rotor 1 +x, 2 +y, 3 -x, 4 -y).
std::vector<RotorDisk> Quad(const Eigen::Vector3d& c, int vehicle, double T = kHoverT) {
  std::vector<RotorDisk> r;
  const Eigen::Vector3d arms[4] = {{kArm, 0, 0}, {0, kArm, 0}, {-kArm, 0, 0}, {0, -kArm, 0}};
  for (const auto& a : arms) r.push_back({c + a, Eigen::Vector3d::UnitZ(), T, kR, vehicle});
  return r;
}

std::vector<RotorDisk> Pair(const Eigen::Vector3d& lower_centre) {
  auto up = Quad({0, 0, 1.0}, 0);
  const auto lo = Quad(lower_centre, 1);
  up.insert(up.end(), lo.begin(), lo.end());
  return up;
}

TEST(Wake, InducedVelocityIsMomentumTheory) {
  const double T = 1.3, R = 0.12, rho = 1.225;
  const double vh = InducedVelocity(T, R, rho);
  EXPECT_NEAR(T, 2.0 * rho * M_PI * R * R * vh * vh, 1e-12);  // T = 2 rho A v_h^2
  EXPECT_EQ(InducedVelocity(0.0, R, rho), 0.0);
}

TEST(Wake, FiniteEverywhereAndBoundedByTwiceVh) {
  const PropwashConfig cfg;
  const RotorDisk src{{0, 0, 0}, Eigen::Vector3d::UnitZ(), kHoverT, kR, 0};
  const double vh = InducedVelocity(kHoverT, kR, cfg.rho_kgpm3);
  // Directly under the rotor, from d -> 0 to far below.
  double prev_far = INFINITY;
  for (double d : {1e-12, 1e-9, 1e-6, 1e-3, 0.01, 0.1, 0.3, 0.69, 1.0, 3.0, 10.0, 100.0}) {
    const double u = WakeSpeed(cfg, src, {0, 0, -d});
    EXPECT_TRUE(std::isfinite(u)) << d;
    EXPECT_GT(u, 0.0) << d;
    EXPECT_LE(u, 2.0 * vh) << d;
    EXPECT_GT(WakeWidth(cfg, kR, d), 0.0) << d;
    if (d >= 3.0) {
      EXPECT_LT(u, prev_far);  // decays far below
      prev_far = u;
    }
  }
  EXPECT_NEAR(WakeSpeed(cfg, src, {0, 0, -1e-12}), vh, 1e-6 * vh);  // v_h at the disk
  // Far below, u_c b is the momentum-flux constant 2 R v_h: decay ~ 1/distance.
  const double s = 50.0;
  EXPECT_NEAR(WakeSpeed(cfg, src, {0, 0, -s}) * WakeWidth(cfg, kR, s), 2 * kR * vh, 1e-3 * 2 * kR * vh);
}

TEST(Wake, MomentumFluxEqualsThrustFarBelow) {
  // rho * integral u^2 dA over a plane far below ~ T (up to the Gaussian cutoff).
  const PropwashConfig cfg;
  const RotorDisk src{{0, 0, 0}, Eigen::Vector3d::UnitZ(), kHoverT, kR, 0};
  const double s = 20.0, b = WakeWidth(cfg, kR, s), dr = b / 2000;
  double J = 0.0;
  for (double r = dr / 2; r < 3.5 * b; r += dr) {
    const double u = WakeSpeed(cfg, src, {r, 0, -s});
    J += cfg.rho_kgpm3 * u * u * 2 * M_PI * r * dr;
  }
  const double growth = 0.5 * (1 + s / std::hypot(s, kR));
  const double k2 = cfg.cutoff_widths * cfg.cutoff_widths, e = std::exp(-k2);
  // Closed form of the truncated, shifted Gaussian's flux relative to the full one.
  const double trunc = ((1 - std::exp(-2 * k2)) / 2 - 2 * e * (1 - e) + e * e * k2) / (0.5 * (1 - e) * (1 - e));
  EXPECT_NEAR(J, kHoverT * growth * growth * trunc, 1e-3 * kHoverT);
  EXPECT_GT(trunc, 0.99);
}

TEST(Wake, NothingAboveOrBeside) {
  const PropwashConfig cfg;
  const RotorDisk src{{0, 0, 0}, Eigen::Vector3d::UnitZ(), kHoverT, kR, 0};
  for (double z : {0.0, 1e-9, 0.1, 2.0}) EXPECT_EQ(WakeSpeed(cfg, src, {0, 0, z}), 0.0) << z;
  const double s = 0.5, b = WakeWidth(cfg, kR, s);
  EXPECT_GT(WakeSpeed(cfg, src, {0.99 * cfg.cutoff_widths * b, 0, -s}), 0.0);
  EXPECT_EQ(WakeSpeed(cfg, src, {cfg.cutoff_widths * b, 0, -s}), 0.0);
  // Tilted rotor: the wake follows the thrust axis.
  const Eigen::Vector3d a = Eigen::Vector3d(0.3, 0, 1).normalized();
  const RotorDisk tilted{{0, 0, 0}, a, kHoverT, kR, 0};
  EXPECT_GT(WakeSpeed(cfg, tilted, -0.5 * a), WakeSpeed(cfg, tilted, {0, 0, -0.5}));
}

TEST(Propwash, NoEffectBesideOrAboveAVehicle) {
  const PropwashConfig cfg;
  // Beside: same height, 1 m apart.
  auto side = Quad({0, 0, 1}, 0);
  auto other = Quad({1.0, 0, 1}, 1);
  side.insert(side.end(), other.begin(), other.end());
  for (double f : ThrustFactors(cfg, side)) EXPECT_EQ(f, 1.0);
  // Lower vehicle far to the side (beyond the wake) and 0.5 m down.
  for (double f : ThrustFactors(cfg, Pair({1.5, 0, 0.5}))) EXPECT_EQ(f, 1.0);
  // Directly under: the upper vehicle is unaffected by the lower one's wake.
  const auto f = ThrustFactors(cfg, Pair({0, 0, 0.5}));
  for (int i = 0; i < 4; ++i) EXPECT_EQ(f[i], 1.0) << i;
  for (int i = 4; i < 8; ++i) EXPECT_LT(f[i], 1.0) << i;
}

TEST(Propwash, OwnRotorsDoNotCount) {
  const PropwashConfig cfg;
  auto stack = Quad({0, 0, 1}, 0);
  auto lower = Quad({0, 0, 0.5}, 0);  // same vehicle id
  stack.insert(stack.end(), lower.begin(), lower.end());
  for (double f : ThrustFactors(cfg, stack)) EXPECT_EQ(f, 1.0);
}

double TotalFactor(const std::vector<double>& f) { return f[4] + f[5] + f[6] + f[7]; }

TEST(Propwash, LossGrowsAsTheLowerVehicleMovesUnder) {
  const PropwashConfig cfg;
  double prev = 4.0;
  for (double x : {1.2, 0.9, 0.7, 0.5, 0.35, 0.2, 0.1, 0.0}) {
    const double total = TotalFactor(ThrustFactors(cfg, Pair({x, 0, 0.5})));
    EXPECT_LE(total, prev) << "x " << x;
    prev = total;
  }
  EXPECT_LT(prev, 4.0 - 0.1);  // a clear loss when centred
}

TEST(Propwash, SymmetricImmersionNoMomentPartialImmersionMoment) {
  const PropwashConfig cfg;
  const auto f = ThrustFactors(cfg, Pair({0, 0, 0.5}));
  EXPECT_NEAR(f[4], f[6], 1e-12);  // +x and -x
  EXPECT_NEAR(f[5], f[7], 1e-12);  // +y and -y
  // Lower vehicle displaced toward -x: its +x rotor sits under the upper
  // vehicle, its -x rotor outside -> unequal factors -> a pitch moment.
  const auto g = ThrustFactors(cfg, Pair({-0.4, 0, 0.5}));
  EXPECT_LT(g[4], g[6] - 0.05);
  EXPECT_NEAR(g[5], g[7], 1e-12);  // still symmetric in y
  // With equal commands the pitch force U3 = T3 - T1 = T (g[6] - g[4]) > 0.
  EXPECT_GT(g[6] - g[4], 0.0);
  // Mirror image: displaced toward +x gives the opposite moment, same size.
  const auto h = ThrustFactors(cfg, Pair({0.4, 0, 0.5}));
  EXPECT_NEAR(h[4] - h[6], g[6] - g[4], 1e-12);
}

TEST(Propwash, PartialImmersionOfOneDiskIsBetweenNoneAndFull) {
  PropwashConfig cfg;
  std::vector<RotorDisk> r = {{{0, 0, 1}, Eigen::Vector3d::UnitZ(), kHoverT, kR, 0},
                              {{0, 0, 0.8}, Eigen::Vector3d::UnitZ(), kHoverT, kR, 1}};
  const double full = ThrustFactors(cfg, r)[1];
  r[1].p_W.x() = kR;  // hub under the upper disk's tip
  const double half = ThrustFactors(cfg, r)[1];
  r[1].p_W.x() = 1.0;
  const double none = ThrustFactors(cfg, r)[1];
  EXPECT_LT(full, half);
  EXPECT_LT(half, none);
  EXPECT_EQ(none, 1.0);
}

TEST(Propwash, ThrustFactorIsMomentumTheoryAtConstantPower) {
  const double vh = 4.0;
  EXPECT_EQ(ThrustFactor(0.0, vh), 1.0);
  double prev = 1.0;
  for (double w : {0.1, 1.0, 4.0, 10.0, 100.0}) {
    const double f = ThrustFactor(w, vh);
    // Constant power P = T (w + v_i) = T_h v_h and T = 2 rho A v_i (w + v_i):
    // v_i = f^2 v_h (T/T_h = v_i (w + v_i) / v_h^2 and = v_h / (w + v_i)).
    const double vi = vh / f - w;
    EXPECT_NEAR(vi * (w + vi) / (vh * vh), f, 1e-10) << w;
    EXPECT_GT(f, 0.0);
    EXPECT_LT(f, prev);
    EXPECT_GE(f, vh / (vh + w) - 1e-15);  // never below the v_h / (v_h + w) bound
    prev = f;
  }
}

TEST(Propwash, DisabledGivesOne) {
  PropwashConfig cfg;
  cfg.enabled = false;
  for (double f : ThrustFactors(cfg, Pair({0, 0, 0.5}))) EXPECT_EQ(f, 1.0);
  EXPECT_EQ(WakeSpeedAt(cfg, Pair({0, 0, 0.5})).norm(), 0.0);
}

TEST(Propwash, HubOnlySamplingAndBadConfig) {
  PropwashConfig cfg;
  cfg.disk_samples = 1;
  const auto f = ThrustFactors(cfg, Pair({0, 0, 0.5}));
  EXPECT_LT(f[4], 1.0);
  auto expect_field = [](PropwashConfig c, const std::string& field) {
    try {
      c.validate();
      ADD_FAILURE() << "no error for " << field;
    } catch (const std::invalid_argument& e) {
      EXPECT_EQ(std::string(e.what()).rfind(field + ":", 0), 0u) << e.what();
    }
  };
  EXPECT_NO_THROW(PropwashConfig{}.validate());
  PropwashConfig b;
  b.rho_kgpm3 = 0.0;
  expect_field(b, "rho_kgpm3");
  b = PropwashConfig{};
  b.spreading_rate = -0.1;
  expect_field(b, "spreading_rate");
  b = PropwashConfig{};
  b.disk_samples = 0;
  expect_field(b, "disk_samples");
  b = PropwashConfig{};
  b.sample_radius_fraction = 1.5;
  expect_field(b, "sample_radius_fraction");
  b = PropwashConfig{};
  b.cutoff_widths = 0.0;
  expect_field(b, "cutoff_widths");
}

// One random vehicle of the broad-phase tests at centre c: yawed, tilted
// (some past 70 deg, some upside down), of random arm and rotor radius, a
// tenth with its motors off; its four rotors appended to `rotors`, its hull
// returned.
WakeVehicle AddRandomVehicle(const Eigen::Vector3d& c, int v, std::mt19937_64& rng, std::vector<RotorDisk>& rotors) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const double tilt = u(rng) < 0.8 ? 0.4 * u(rng) : M_PI * u(rng);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(2 * M_PI * u(rng), Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(tilt, Eigen::Vector3d::UnitX()));
  const Eigen::Matrix3d R = q.toRotationMatrix();
  const double arm = 0.1 + 0.3 * u(rng), radius = 0.05 + 0.2 * u(rng);
  const bool off = u(rng) < 0.1;
  const Eigen::Vector3d arms[4] = {{arm, 0, 0}, {0, arm, 0}, {-arm, 0, 0}, {0, -arm, 0}};
  for (int k = 0; k < 4; ++k)
    rotors.push_back(RotorDisk{c + R * arms[k], R.col(2), off ? 0.0 : 1.0 + 5.0 * u(rng), radius, v});
  return WakeVehicle{c, q * Eigen::Vector3d::UnitZ(), arm, radius, !off};
}

// The spatial filter of WakeSpeedAt's broad phase (a horizontal grid with a
// reach per source vehicle) must leave exactly the sources of the all-pairs
// vehicle-level test: formations, stacks, wide and tight spreads, tilted
// and upside-down vehicles, motors off, mixed rotor radii, interleaved rotors.
TEST(Propwash, SpatialFilterFindsTheSameSourcesAsAllPairs) {
  std::mt19937_64 rng(1717);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const PropwashConfig cfg;
  int with_sources = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const int nv = 2 + static_cast<int>(u(rng) * 70);
    const double spread = trial % 4 == 0 ? 1.0 : trial % 4 == 1 ? 5.0 : trial % 4 == 2 ? 20.0 : 60.0;
    const double height = trial % 3 == 0 ? 0.2 : trial % 3 == 1 ? 3.0 : 15.0;
    std::vector<RotorDisk> rotors;
    for (int v = 0; v < nv; ++v) {
      Eigen::Vector3d c(spread * (u(rng) - 0.5), spread * (u(rng) - 0.5), height * u(rng));
      if (v > 0 && u(rng) < 0.3) {  // stacked over or under an earlier vehicle
        c.head<2>() =
            rotors[4 * static_cast<int>(u(rng) * v)].p_W.head<2>() + 0.3 * Eigen::Vector2d(u(rng) - 0.5, u(rng) - 0.5);
      }
      AddRandomVehicle(c, v, rng, rotors);
    }
    if (trial % 10 == 9) std::shuffle(rotors.begin(), rotors.end(), rng);  // a vehicle's rotors not together
    const auto filtered = WakeSources(cfg, rotors), all = WakeSources(cfg, rotors, true);
    ASSERT_EQ(filtered, all) << "trial " << trial << ", " << nv << " vehicles";
    for (const auto& l : all) with_sources += !l.empty();
  }
  EXPECT_GT(with_sources, 400);  // the configurations do put vehicles in others' wakes
}

// The vehicle-level broad phase: the thrust factors of the involved
// vehicles' rotors alone are bit for bit those of all rotors, and every other
// factor is exactly 1 (random formations, stacks, tilted and upside-down
// vehicles, motors off; fewer and more than the grid's 12 vehicles).
TEST(Propwash, WakeNeighboursLeaveOutOnlyFactorsOfOne) {
  std::mt19937_64 rng(2203);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  const PropwashConfig cfg;
  int reduced = 0, wakes = 0, none = 0;
  for (int trial = 0; trial < 600; ++trial) {
    const int nv = 2 + static_cast<int>(u(rng) * (trial % 2 == 0 ? 10 : 60));
    const double spread = trial % 4 == 0 ? 1.0 : trial % 4 == 1 ? 4.0 : trial % 4 == 2 ? 15.0 : 50.0;
    const double height = trial % 3 == 0 ? 0.2 : trial % 3 == 1 ? 3.0 : 12.0;
    std::vector<RotorDisk> rotors;
    std::vector<WakeVehicle> hulls;
    for (int v = 0; v < nv; ++v) {
      Eigen::Vector3d c(spread * (u(rng) - 0.5), spread * (u(rng) - 0.5), height * u(rng));
      if (v > 0 && u(rng) < 0.3)  // stacked over or under an earlier vehicle
        c.head<2>() =
            hulls[static_cast<int>(u(rng) * v)].centre_W.head<2>() + 0.5 * Eigen::Vector2d(u(rng) - 0.5, u(rng) - 0.5);
      hulls.push_back(AddRandomVehicle(c, v, rng, rotors));
    }
    const std::vector<double> all = ThrustFactors(cfg, rotors);
    std::vector<char> involved;
    const bool any = WakeNeighbours(cfg, hulls, involved);
    ASSERT_EQ(involved.size(), hulls.size());
    std::vector<RotorDisk> some;
    for (const RotorDisk& d : rotors)
      if (involved[d.vehicle]) some.push_back(d);
    EXPECT_EQ(any, !some.empty());
    const std::vector<double> f = ThrustFactors(cfg, some);
    size_t r = 0;
    for (size_t i = 0; i < rotors.size(); ++i) {
      const double expected = involved[rotors[i].vehicle] ? f[r++] : 1.0;
      ASSERT_EQ(all[i], expected) << "trial " << trial << ", rotor " << i << " of " << nv << " vehicles";
      wakes += all[i] < 1.0;
    }
    reduced += some.size() < rotors.size();
    none += !any;
  }
  // The configurations put rotors in wakes, leave some vehicles out and
  // some trials without any vehicle in a wake.
  EXPECT_GT(wakes, 500);
  EXPECT_GT(reduced, 300);
  EXPECT_GT(none, 20);
}

}  // namespace
}  // namespace raven::vehicles
