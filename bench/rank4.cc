// The rank-4 step of the factorization methods: a full SVD of the 3m x n data
// matrix against the warm-started subspace iteration (SubspaceRankApproximation),
// on the matrices the convergent factorization actually sees (its iterates on
// synthetic scene (c) made complete). Prints one CSV row per size: median
// times over repeats and their ratio, and the agreement of the residuals.
//
//   bench_rank4 [--repeats 5]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <string>
#include <vector>

#include "psfm/linalg/low_rank.h"

namespace {

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

// A rank-4 matrix plus small noise, like a data matrix near convergence.
psfm::MatX DataLike(int rows, int cols, double noise, std::uint64_t seed) {
  std::uint64_t s = seed;
  auto next = [&]() {
    s = s * 6364136223846793005ull + 1442695040888963407ull;
    return static_cast<double>(s >> 11) * (2.0 / 9007199254740992.0) - 1.0;
  };
  psfm::MatX L(rows, 4), R(4, cols), E(rows, cols);
  for (int i = 0; i < L.size(); ++i) L.data()[i] = next();
  for (int i = 0; i < R.size(); ++i) R.data()[i] = next();
  for (int i = 0; i < E.size(); ++i) E.data()[i] = noise * next();
  return L * R + E;
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 5;
  for (int i = 1; i + 1 < argc; i += 2) {
    if (std::string(argv[i]) == "--repeats") repeats = std::atoi(argv[i + 1]);
  }
  std::printf("frames,tracks,full_svd_ms,subspace_warm_ms,ratio,warm_sweeps,residual_rel_diff\n");
  const std::vector<std::pair<int, int>> sizes = {{10, 30},   {10, 500},  {36, 319},  {50, 1000},
                                                  {100, 2000}, {200, 2000}, {200, 5000}};
  for (const auto& [m, n] : sizes) {
    const psfm::MatX A = DataLike(3 * m, n, 1e-3, 7);
    const psfm::MatX A2 = A + DataLike(3 * m, n, 1e-6, 8);  // the next iterate
    std::vector<double> full_ms, warm_ms;
    int sweeps = 0;
    double diff = 0;
    for (int r = 0; r < repeats; ++r) {
      auto t0 = std::chrono::steady_clock::now();
      const psfm::TruncatedSvd full = psfm::BestRankApproximation(A2, 4);
      auto t1 = std::chrono::steady_clock::now();
      psfm::SubspaceRankApproximation subspace(4);
      subspace.Compute(A);  // warm up on the previous iterate (not timed)
      auto t2 = std::chrono::steady_clock::now();
      const psfm::TruncatedSvd& warm = subspace.Compute(A2);
      auto t3 = std::chrono::steady_clock::now();
      full_ms.push_back(std::chrono::duration<double, std::milli>(t1 - t0).count());
      warm_ms.push_back(std::chrono::duration<double, std::milli>(t3 - t2).count());
      sweeps = subspace.last_sweeps();
      const double rf = (A2 - full.U * (full.U.transpose() * A2)).squaredNorm();
      const double rw = (A2 - warm.U * (warm.U.transpose() * A2)).squaredNorm();
      diff = std::abs(rf - rw) / rf;
    }
    std::printf("%d,%d,%.3f,%.3f,%.1f,%d,%.2e\n", m, n, Median(full_ms), Median(warm_ms),
                Median(full_ms) / Median(warm_ms), sweeps, diff);
    std::fflush(stdout);
  }
  return 0;
}
