// Seeded random streams: one independent stream per consumer, derived from
// (run seed, stream name), so adding a consumer never shifts another's draws.
#pragma once

#include <cstdint>
#include <random>
#include <string>

#include <Eigen/Core>

namespace raven::engine {

// SplitMix64 finaliser: a well-mixed 64-bit hash of x.
uint64_t Mix64(uint64_t x);
// Seed for the named stream of a run.
uint64_t StreamSeed(uint64_t run_seed, const std::string& stream);

class RandomStream {
 public:
  RandomStream(uint64_t run_seed, const std::string& stream) : gen_(StreamSeed(run_seed, stream)) {}
  double gaussian() { return normal_(gen_); }
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform_(gen_); }
  Eigen::Vector3d gaussian3() { return {gaussian(), gaussian(), gaussian()}; }

 private:
  std::mt19937_64 gen_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  std::uniform_real_distribution<double> uniform_{0.0, 1.0};
};

// White noise with an optional constant bias, per axis of a 3-vector.
struct NoiseConfig {
  double sigma = 0.0;  // standard deviation of the white part [unit of the signal]
  double bias = 0.0;   // constant offset added on every axis [unit of the signal]
};

inline Eigen::Vector3d Corrupt(const Eigen::Vector3d& v, const NoiseConfig& n, RandomStream& rng) {
  if (n.sigma == 0.0 && n.bias == 0.0) return v;
  return v + n.sigma * rng.gaussian3() + Eigen::Vector3d::Constant(n.bias);
}

}  // namespace raven::engine
