// The project's one random-number generator.
//
// Paths, training episodes and exploration noise must be pure functions of
// their seeds on every compiler and standard library, so nothing here uses
// <random>'s distributions (their output is implementation-defined). The
// generator is xoshiro256** (Blackman & Vigna), seeded by expanding a 64-bit
// seed with SplitMix64. The mappings are fixed and documented:
//   Uniform01():   (next() >> 11) * 2^-53, a double in [0, 1)
//   Uniform(a,b):  a + (b - a) * Uniform01()
//   Normal():      Box-Muller, z = sqrt(-2 ln(1 - u1)) * cos(2 pi u2), one
//                  value per call (no cached second value, so the state is
//                  just the four words below)
//   Below(n):      Lemire's unbiased multiply-and-reject, in [0, n)
#pragma once

#include <array>
#include <cstdint>

namespace pf {

class Rng {
 public:
  using State = std::array<std::uint64_t, 4>;

  explicit Rng(std::uint64_t seed = 0) { Seed(seed); }

  void Seed(std::uint64_t seed) {
    for (auto& word : s_) word = SplitMix64(seed);
  }

  std::uint64_t Next() {
    const std::uint64_t result = Rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }

  double Uniform01() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform01(); }
  double Normal();
  std::uint64_t Below(std::uint64_t n);

  const State& state() const { return s_; }
  void set_state(const State& s) { s_ = s; }

  // Expands a seed into well-mixed words; also used to derive independent
  // seeds (e.g. one per training episode) from a run seed.
  static std::uint64_t SplitMix64(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ULL);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
    return z ^ (z >> 31);
  }

 private:
  static std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  State s_{};
};

}  // namespace pf
