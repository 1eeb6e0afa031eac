#include "engine/random.h"

#include <gtest/gtest.h>

namespace raven::engine {
namespace {

TEST(RandomStream, SameSeedAndNameGiveSameDraws) {
  RandomStream a(5, "noise/0"), b(5, "noise/0");
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.gaussian(), b.gaussian());
}

TEST(RandomStream, StreamsAreIndependentOfEachOther) {
  RandomStream a(5, "noise/0"), b(5, "noise/1"), c(6, "noise/0");
  int same_ab = 0, same_ac = 0;
  for (int i = 0; i < 100; ++i) {
    const double x = a.gaussian();
    same_ab += x == b.gaussian();
    same_ac += x == c.gaussian();
  }
  EXPECT_EQ(same_ab, 0);
  EXPECT_EQ(same_ac, 0);
}

TEST(Noise, WhiteNoiseHasTheConfiguredSpreadAndBias) {
  RandomStream rng(1, "test");
  const NoiseConfig n{0.01, 0.002};
  double sum = 0, sq = 0;
  const int N = 20000;
  for (int i = 0; i < N; ++i) {
    const double x = Corrupt(Eigen::Vector3d::Zero(), n, rng).x();
    sum += x;
    sq += x * x;
  }
  const double mean = sum / N, sd = std::sqrt(sq / N - mean * mean);
  EXPECT_NEAR(mean, 0.002, 4 * 0.01 / std::sqrt(N));
  EXPECT_NEAR(sd, 0.01, 0.0005);
  EXPECT_EQ(Corrupt(Eigen::Vector3d(1, 2, 3), NoiseConfig{}, rng), Eigen::Vector3d(1, 2, 3));
}

}  // namespace
}  // namespace raven::engine
