#include "engine/delay_line.h"

#include <gtest/gtest.h>

#include "engine/schedule.h"

namespace raven::engine {
namespace {

TEST(DelayLine, StepArrivesExactlyDelayLater) {
  for (int d : {0, 1, 7, 40}) {
    DelayLine<double> line(d, 0.0);
    int arrived = -1;
    for (int k = 0; k < 100; ++k) {
      const double in = k >= 10 ? 1.0 : 0.0;  // a step at push 10
      const double out = line.push(in);
      if (out == 1.0 && arrived < 0) arrived = k;
    }
    EXPECT_EQ(arrived, 10 + d) << "delay " << d;
  }
}

TEST(DelayLine, HoldsInitialValueAndPreservesOrder) {
  DelayLine<int> line(3, -1);
  EXPECT_EQ(line.push(1), -1);
  EXPECT_EQ(line.push(2), -1);
  EXPECT_EQ(line.push(3), -1);
  EXPECT_EQ(line.push(4), 1);
  EXPECT_EQ(line.push(5), 2);
  EXPECT_EQ(line.delay_steps(), 3);
  EXPECT_THROW(DelayLine<int>(-1, 0), std::invalid_argument);
}

TEST(Schedule, WholeStepsAndRates) {
  EXPECT_EQ(WholeSteps(0.04, 0.001), 40);
  EXPECT_EQ(WholeSteps(0.0, 0.001), 0);
  EXPECT_EQ(WholeSteps(0.0405, 0.001), -1);
  EXPECT_EQ(RateFromHz(100, 0.001).period_steps, 10);
  EXPECT_EQ(RateFromHz(1000, 0.001).period_steps, 1);
  EXPECT_EQ(RateFromHz(300, 0.001).period_steps, -1);   // 3.33 steps
  EXPECT_EQ(RateFromHz(2000, 0.001).period_steps, -1);  // faster than physics
  const Rate r = RateFromHz(100, 0.001);
  int runs = 0;
  for (long long k = 0; k < 1000; ++k) runs += r.due(k);
  EXPECT_EQ(runs, 100);
}

}  // namespace
}  // namespace raven::engine
