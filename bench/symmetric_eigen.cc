// ComputeSmallestEigenpair (linalg/symmetric_eigen.h) against Eigen's dense
// SelfAdjointEigenSolver, for N = 4 and 12, on the normal matrices the bilinear
// method builds: per camera C_iᵀC_i = Σ_j (I − p pᵀ) ⊗ P_j P_jᵀ (12 x 12), per
// point D_jᵀD_j = Σ_i M_iᵀ (I − p pᵀ) M_i (4 x 4), from a synthetic scene in
// Hartley-normalized units with image noise `noise` (0: an exact null vector,
// λ_min ≈ 1e-16 |A|). Warm starts: the minimizer (by the dense solver) as is,
// and perturbed by 1e-6 and 1e-3 in a random direction (the inner iteration
// converged, near and far from convergence).
//
// Prints one CSV row per (N, noise, method): the median over repeats of ns per
// call over the batch, the speed-up over the dense solver, the fallback rate,
// the mean factorizations and solves per call, and the worst excess of the
// Rayleigh quotient over the dense solver's λ_min relative to max |a_ij|. Then
// the LDLᵀ kernel alone against Eigen::LLT and Eigen::LDLT.
//
//   bench_symmetric_eigen [--batch 10000] [--repeats 7]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>

#include "bench_support.h"
#include "psfm/core/types.h"
#include "psfm/linalg/symmetric_eigen.h"

namespace {

using Clock = std::chrono::steady_clock;

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

template <int N>
using MatN = Eigen::Matrix<double, N, N>;
template <int N>
using VecN = Eigen::Matrix<double, N, 1>;
template <int N>
using Batch = std::vector<MatN<N>, Eigen::aligned_allocator<MatN<N>>>;
template <int N>
using Vectors = std::vector<VecN<N>, Eigen::aligned_allocator<VecN<N>>>;

// A scene: points in [-1, 1]³, cameras on a sphere of radius 5 looking at the
// origin, focal length 4 (image coordinates of order 1, as after Hartley
// normalization); cameras and points scaled to unit norm as in the bilinear method.
struct Scene {
  std::vector<psfm::Mat34, Eigen::aligned_allocator<psfm::Mat34>> cameras;
  std::vector<psfm::Vec4, Eigen::aligned_allocator<psfm::Vec4>> points;
};

Scene MakeScene(int num_cameras, int num_points, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  std::normal_distribution<double> normal;
  Scene scene;
  for (int j = 0; j < num_points; ++j) {
    const psfm::Vec4 P(uniform(rng), uniform(rng), uniform(rng), 1.0);
    scene.points.push_back(P.normalized());
  }
  for (int i = 0; i < num_cameras; ++i) {
    const psfm::Vec3 center = 5.0 * psfm::Vec3(normal(rng), normal(rng), normal(rng)).normalized();
    const psfm::Vec3 z = -center.normalized();
    const psfm::Vec3 x = z.unitOrthogonal();
    const psfm::Vec3 y = z.cross(x);
    psfm::Mat3 R;
    R << x.transpose(), y.transpose(), z.transpose();
    psfm::Mat34 Rt;
    Rt << R, -R * center;
    const psfm::Mat3 K = psfm::Vec3(4.0, 4.0, 1.0).asDiagonal();
    const psfm::Mat34 M = K * Rt;
    scene.cameras.push_back(M / M.norm());
  }
  return scene;
}

// The unit image ray of M P with image noise, as the bilinear method uses it.
psfm::Vec3 Observe(const psfm::Mat34& M, const psfm::Vec4& P, double noise, std::mt19937_64& rng) {
  std::normal_distribution<double> normal;
  const psfm::Vec3 q = M * P;
  psfm::Vec3 p(q(0) / q(2) + noise * normal(rng), q(1) / q(2) + noise * normal(rng), 1.0);
  return p.normalized();
}

// `count` camera normal matrices (12 x 12) or point normal matrices (4 x 4), each
// with the minimizer that generated it (the true camera / point).
template <int N>
void MakeBatch(int count, double noise, std::uint64_t seed, Batch<N>* matrices, Vectors<N>* truth) {
  std::mt19937_64 rng(seed);
  while (static_cast<int>(matrices->size()) < count) {
    const Scene scene = MakeScene(N == 12 ? 4 : 10, N == 12 ? 50 : 4, rng);
    if constexpr (N == 12) {
      for (const psfm::Mat34& M : scene.cameras) {
        MatN<12> A = MatN<12>::Zero();
        for (const psfm::Vec4& P : scene.points) {
          const psfm::Vec3 p = Observe(M, P, noise, rng);
          const psfm::Mat3 proj = psfm::Mat3::Identity() - p * p.transpose();
          const psfm::Mat4 PP = P * P.transpose();
          for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c) A.block<4, 4>(4 * r, 4 * c) += proj(r, c) * PP;
        }
        VecN<12> m;
        m << M.row(0).transpose(), M.row(1).transpose(), M.row(2).transpose();
        matrices->push_back(A);
        truth->push_back(m.normalized());
      }
    } else {
      for (const psfm::Vec4& P : scene.points) {
        MatN<4> D = MatN<4>::Zero();
        for (const psfm::Mat34& M : scene.cameras) {
          const psfm::Vec3 p = Observe(M, P, noise, rng);
          D += M.transpose() * (psfm::Mat3::Identity() - p * p.transpose()) * M;
        }
        matrices->push_back(D);
        truth->push_back(P);
      }
    }
  }
}

template <int N>
Vectors<N> Perturbed(const Batch<N>& matrices, double size, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  Vectors<N> out;
  for (const MatN<N>& A : matrices) {
    Eigen::SelfAdjointEigenSolver<MatN<N>> dense(A);
    VecN<N> g;
    for (int i = 0; i < N; ++i) g(i) = normal(rng);
    out.push_back(dense.eigenvectors().col(0) + size * g.normalized());
  }
  return out;
}

struct Row {
  double ns = 0, fallback_rate = 0, factorizations = 0, solves = 0, worst_excess = 0;
};

template <int N, typename Call>
Row Time(const Batch<N>& matrices, int repeats, Call&& call) {
  std::vector<double> ns;
  Row row;
  volatile double sink = 0;
  for (int r = 0; r < repeats; ++r) {
    double checksum = 0;
    const auto t0 = Clock::now();
    for (std::size_t k = 0; k < matrices.size(); ++k) checksum += call(k, nullptr);
    const auto t1 = Clock::now();
    sink = sink + checksum;
    ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / matrices.size());
  }
  row.ns = Median(ns);
  for (std::size_t k = 0; k < matrices.size(); ++k) call(k, &row);  // statistics, untimed
  row.fallback_rate /= matrices.size();
  row.factorizations /= matrices.size();
  row.solves /= matrices.size();
  return row;
}

template <int N>
void Run(int batch, int repeats, double noise, std::uint64_t seed) {
  Batch<N> matrices;
  Vectors<N> truth;
  MakeBatch<N>(batch, noise, seed, &matrices, &truth);
  matrices.resize(batch);
  std::vector<double> lambda, scale;
  for (const MatN<N>& A : matrices) {
    lambda.push_back(Eigen::SelfAdjointEigenSolver<MatN<N>>(A, Eigen::EigenvaluesOnly).eigenvalues()(0));
    scale.push_back(A.cwiseAbs().maxCoeff());
  }
  const Vectors<N> warm0 = Perturbed<N>(matrices, 0.0, seed + 3);
  const Vectors<N> warm6 = Perturbed<N>(matrices, 1e-6, seed + 1);
  const Vectors<N> warm3 = Perturbed<N>(matrices, 1e-3, seed + 2);

  const Row dense = Time<N>(matrices, repeats, [&](std::size_t k, Row*) {
    Eigen::SelfAdjointEigenSolver<MatN<N>> solver(matrices[k]);
    return solver.eigenvectors()(0, 0) + solver.eigenvalues()(0);
  });
  auto ours = [&](const Vectors<N>* warm) {
    return Time<N>(matrices, repeats, [&, warm](std::size_t k, Row* row) {
      const psfm::SmallestEigenpair<N> e =
          psfm::ComputeSmallestEigenpair<N>(matrices[k], warm ? &(*warm)[k] : nullptr);
      if (row) {
        row->fallback_rate += e.fell_back;
        row->factorizations += e.factorizations;
        row->solves += e.iterations;
        row->worst_excess = std::max(row->worst_excess, (e.value - lambda[k]) / scale[k]);
      }
      return e.vector(0) + e.value;
    });
  };
  const Row cold = ours(nullptr), w0 = ours(&warm0), w6 = ours(&warm6), w3 = ours(&warm3);
  auto print = [&](const char* method, const Row& row) {
    std::printf("%d,%g,%s,%.1f,%.2f,%.4f,%.2f,%.2f,%.1e\n", N, noise, method, row.ns,
                dense.ns / row.ns, row.fallback_rate, row.factorizations, row.solves,
                row.worst_excess);
  };
  print("eigen_selfadjoint", dense);
  print("ours_cold", cold);
  print("ours_warm_exact", w0);
  print("ours_warm_1e-6", w6);
  print("ours_warm_1e-3", w3);
  std::fflush(stdout);
}

// The factorization alone, of A − σI with σ just below λ_min.
template <int N>
void RunFactorization(int batch, int repeats, std::uint64_t seed) {
  Batch<N> matrices;
  Vectors<N> truth;
  MakeBatch<N>(batch, 1e-3, seed, &matrices, &truth);
  matrices.resize(batch);
  for (MatN<N>& A : matrices) A.diagonal().array() += 1e-12 * A.cwiseAbs().maxCoeff();
  const VecN<N> b = VecN<N>::Ones();
  auto time = [&](auto&& call) {
    std::vector<double> ns;
    volatile double sink = 0;
    for (int r = 0; r < repeats; ++r) {
      double checksum = 0;
      const auto t0 = Clock::now();
      for (const MatN<N>& A : matrices) checksum += call(A);
      const auto t1 = Clock::now();
      sink = sink + checksum;
      ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count() / matrices.size());
    }
    return Median(ns);
  };
  const double ours = time([&](const MatN<N>& A) {
    psfm::internal::ShiftedLdlt<N> f;
    return f.Factor(A, 0.0) ? f.Solve(b)(0) : 0.0;
  });
  const double llt = time([&](const MatN<N>& A) {
    Eigen::LLT<MatN<N>> f(A);
    return f.solve(b)(0);
  });
  const double ldlt = time([&](const MatN<N>& A) {
    Eigen::LDLT<MatN<N>> f(A);
    return f.solve(b)(0);
  });
  std::printf("%d,%.1f,%.1f,%.1f\n", N, ours, llt, ldlt);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  int batch = 10000, repeats = 7;
  psfm_bench::ParseIntFlags(argc, argv, {{"--batch", &batch}, {"--repeats", &repeats}});
  std::printf("n,noise,method,ns_per_call,speedup_vs_eigen,fallback_rate,factorizations,solves,"
              "worst_excess_rel\n");
  for (double noise : {0.0, 2e-3}) {
    Run<4>(batch, repeats, noise, 11);
    Run<12>(batch, repeats, noise, 12);
  }
  std::printf("\nn,factor_solve_ns_ours,eigen_llt_ns,eigen_ldlt_ns\n");
  RunFactorization<4>(batch, repeats, 13);
  RunFactorization<12>(batch, repeats, 14);
  return 0;
}
