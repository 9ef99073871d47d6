// BM_MachineSpeed: a fixed reference kernel that measures how fast this machine is right now, for
// the budgets that have no natural peer (tests/README.md, Benchmark budgets). It shares no code
// with the product. Per thread, one iteration is
//   - 2^15 dependent gathers into a private 4 MiB table (seeded xorshift indices: memory latency
//     and cache misses, as in the map and the image passes), and
//   - 2^14 steps of a 3 x 3 double rotation-and-normalise recurrence with a square root (scalar
//     floating point, as in the optimiser and the ray intersections).
#include <benchmark/benchmark.h>

#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

namespace {

constexpr std::size_t kTableWords = std::size_t{1} << 20;  // 4 MiB of uint32
constexpr int kGathers = 1 << 15;
constexpr int kFloatSteps = 1 << 14;

std::uint32_t xorshift(std::uint32_t& s) {
  s ^= s << 13;
  s ^= s >> 17;
  s ^= s << 5;
  return s;
}

void BM_MachineSpeed(benchmark::State& state) {
  std::vector<std::uint32_t> table(kTableWords);
  std::uint32_t seed = 2463534242u;
  for (std::uint32_t& w : table) w = xorshift(seed);
  for (auto _ : state) {
    // Dependent gathers: each index comes from the word read before.
    std::uint32_t i = seed, sum = 0;
    for (int k = 0; k < kGathers; ++k) {
      const std::uint32_t w = table[i & (kTableWords - 1)];
      sum += w;
      i = w ^ (i >> 3);
    }
    // A rotation applied to a vector and renormalised, step after step.
    std::array<double, 3> v{1.0, 0.5, 0.25};
    const double c = std::cos(0.01), s = std::sin(0.01);
    for (int k = 0; k < kFloatSteps; ++k) {
      const double x = c * v[0] - s * v[1], y = s * v[0] + c * v[1], z = 0.999 * v[2] + 0.001 * x;
      const double inv = 1.0 / std::sqrt(x * x + y * y + z * z);
      v = {x * inv, y * inv, z * inv};
    }
    benchmark::DoNotOptimize(sum);
    benchmark::DoNotOptimize(v);
  }
}

}  // namespace

BENCHMARK(BM_MachineSpeed)->Unit(benchmark::kMillisecond);
