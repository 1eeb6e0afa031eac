#include "engine/random.h"

namespace raven::engine {

uint64_t Mix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

uint64_t StreamSeed(uint64_t run_seed, const std::string& stream) {
  uint64_t h = 1469598103934665603ULL;  // FNV-1a of the name
  for (unsigned char c : stream) h = (h ^ c) * 1099511628211ULL;
  return Mix64(Mix64(run_seed) ^ h);
}

}  // namespace raven::engine
