// MINCO s = 3 cost per evaluation (paper Sec. V-B): coefficients + energy + full gradient through
// the band solver, against a dense partial-pivoting LU of the same system. "per_piece" is
// seconds per piece; the band path should be linear in M.
#include <benchmark/benchmark.h>

#include "common/minco_oracle.hpp"
#include "planner/traj/minco.hpp"

namespace {

void setPieceCounters(benchmark::State& state, int M) {
  state.counters["per_piece"] = benchmark::Counter(
      M, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  state.counters["pieces"] = M;
}

void BM_MincoEvalGrad(benchmark::State& state) {
  const int M = static_cast<int>(state.range(0));
  const auto p = gpa::test::randomMincoProblem(M, 42u);
  gpa::traj::MincoS3 minco;
  minco.reset(p.head, p.tail, M);
  // A fixed, non-trivial dK/dc standing in for sampled penalties.
  Eigen::MatrixX3d penaltyGradC(6 * M, 3);
  for (int i = 0; i < penaltyGradC.size(); ++i) penaltyGradC.data()[i] = 0.01 * ((i * 37) % 11 - 5);
  Eigen::MatrixX3d gradC(6 * M, 3);
  Eigen::VectorXd gradT(M);
  Eigen::Matrix3Xd gradQ(3, M - 1);
  Eigen::VectorXd gradTotalT(M);
  for (auto _ : state) {
    minco.setParameters(p.q, p.T);
    double e = minco.energy();
    gradC = penaltyGradC;
    gradT.setZero();
    minco.addEnergyGradient(gradC, gradT);
    minco.propagateGradient(gradC, gradT, gradQ, gradTotalT);
    benchmark::DoNotOptimize(e);
    benchmark::DoNotOptimize(gradQ.data());
    benchmark::DoNotOptimize(gradTotalT.data());
    benchmark::ClobberMemory();
  }
  setPieceCounters(state, M);
}
BENCHMARK(BM_MincoEvalGrad)->Arg(5)->Arg(10)->Arg(20)->Arg(40)->Arg(80);

void BM_MincoDenseReference(benchmark::State& state) {
  const int M = static_cast<int>(state.range(0));
  const auto p = gpa::test::randomMincoProblem(M, 42u);
  for (auto _ : state) {
    Eigen::MatrixX3d c = gpa::test::denseMincoCoefficients(p.head, p.tail, p.q, p.T);
    benchmark::DoNotOptimize(c.data());
    benchmark::ClobberMemory();
  }
  setPieceCounters(state, M);
}
BENCHMARK(BM_MincoDenseReference)->Arg(5)->Arg(10)->Arg(20)->Arg(40);

}  // namespace
