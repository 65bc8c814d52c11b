#include "psfm/linalg/symmetric_eigen.h"

#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/QR>

#include "support/test_support.h"

namespace psfm {
namespace {

template <int N>
using Mat = Eigen::Matrix<double, N, N>;
template <int N>
using Vec = Eigen::Matrix<double, N, 1>;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kUnit = std::numeric_limits<double>::epsilon() / 2;

template <int N>
Vec<N> Gaussian() {
  std::normal_distribution<double> g;
  Vec<N> v;
  for (int i = 0; i < N; ++i) v(i) = g(testing::Rng());
  return v;
}

template <int N>
Mat<N> RandomOrthogonal() {
  Mat<N> G;
  for (int j = 0; j < N; ++j) G.col(j) = Gaussian<N>();
  return Eigen::HouseholderQR<Mat<N>>(G).householderQ() * Mat<N>::Identity();
}

template <int N>
Mat<N> WithSpectrum(const Vec<N>& eigenvalues, const Mat<N>& Q) {
  const Mat<N> A = Q * eigenvalues.asDiagonal() * Q.transpose();
  return 0.5 * (A + A.transpose());
}

// Eigenvalues log-uniform in [lo, hi].
template <int N>
Vec<N> LogUniformSpectrum(double lo, double hi) {
  std::uniform_real_distribution<double> u(std::log(lo), std::log(hi));
  Vec<N> s;
  for (int i = 0; i < N; ++i) s(i) = std::exp(u(testing::Rng()));
  return s;
}

// Like the bilinear normal matrices: Σ q qᵀ over 3N random rank-one terms
// orthogonal to a random unit v, plus relative · |A| v vᵀ.
template <int N>
Mat<N> NearNull(double relative, Vec<N>* null_vector = nullptr) {
  const Vec<N> v = Gaussian<N>().normalized();
  std::uniform_real_distribution<double> scale(0.1, 1.0);
  Mat<N> A = Mat<N>::Zero();
  for (int k = 0; k < 3 * N; ++k) {
    Vec<N> q = Gaussian<N>();
    q -= q.dot(v) * v;
    q *= scale(testing::Rng());
    A += q * q.transpose();
  }
  A += relative * A.cwiseAbs().maxCoeff() * v * v.transpose();
  if (null_vector) *null_vector = v;
  return A;
}

enum class Fallback { kNever, kMay, kAlways };

template <int N>
double MaxAbsLower(const Mat<N>& A) {
  return A.template triangularView<Eigen::Lower>().toDenseMatrix().cwiseAbs().maxCoeff();
}

template <int N>
double RayleighQuotient(const Mat<N>& A, const Vec<N>& x) {
  const Mat<N> S = A.template selfadjointView<Eigen::Lower>();
  return x.dot(S * x) / x.squaredNorm();
}

// Every property the header promises, against Eigen's dense solver.
template <int N>
void CheckResult(const Mat<N>& A, const Vec<N>* warm, const SmallestEigenpair<N>& r,
                 Fallback fallback, const std::string& what) {
  SCOPED_TRACE(what);
  const Mat<N> S = A.template selfadjointView<Eigen::Lower>();
  const Eigen::SelfAdjointEigenSolver<Mat<N>> reference(S);
  const Vec<N> lambda = reference.eigenvalues();
  const double s = MaxAbsLower<N>(A);
  const double norm2 = lambda.cwiseAbs().maxCoeff();
  const Vec<N>& x = r.vector;
  ASSERT_TRUE(x.allFinite());
  EXPECT_NEAR(x.norm(), 1.0, 1e-14);

  // Exact: a residual below tol, λ_min to tol, and the value is x's Rayleigh quotient.
  const double eta = (S * x - r.value * x).norm();
  EXPECT_LE(eta, 1.01e-12 * s + 8 * N * kUnit * norm2)
      << "fell back " << r.fell_back << " solves " << r.iterations << " factorizations "
      << r.factorizations << " value " << r.value << " lambda " << lambda.transpose()
      << " RQ(warm) " << (warm ? RayleighQuotient<N>(A, *warm) : 0.0);
  if (eta > 1e-12 * s && warm) {
    FILE* f = std::fopen("/tmp/eig/case.txt", "w");
    for (int i = 0; i < N * N; ++i) std::fprintf(f, "%.17g\n", A.data()[i]);
    for (int i = 0; i < N; ++i) std::fprintf(f, "%.17g\n", (*warm)(i));
    std::fclose(f);
  }
  EXPECT_NEAR(r.value, lambda(0), 1e-12 * norm2);
  EXPECT_NEAR(r.value, RayleighQuotient<N>(A, x), 8 * N * kUnit * norm2);
  EXPECT_NEAR(r.residual, eta, 8 * N * kUnit * norm2);

  // In the smallest eigenspace: for every split k of the spectrum with a
  // meaningful bound, x's component outside the first k eigenvectors is at most
  // η / (λ_{k+1} − ρ) (Davis–Kahan), plus the reference's own error.
  for (int k = 1; k < N; ++k) {
    if (!(lambda(k) > r.value)) continue;
    const double bound = eta / (lambda(k) - r.value) +
                         20.0 * N * kUnit * norm2 / std::max(lambda(k) - lambda(k - 1), 1e-300);
    if (bound > 0.1) continue;
    const Eigen::Matrix<double, N, Eigen::Dynamic> V = reference.eigenvectors().leftCols(k);
    const double outside = (x - V * (V.transpose() * x)).norm();
    EXPECT_LE(outside, bound) << "split " << k << " gap " << lambda(k) - lambda(k - 1);
  }

  const bool has_warm = warm && warm->allFinite() && warm->cwiseAbs().maxCoeff() > 0;
  if (has_warm) {  // never worse than the warm start, and on its side
    EXPECT_LE(RayleighQuotient<N>(A, x), RayleighQuotient<N>(A, *warm) + 8 * N * kUnit * norm2);
  }
  // The sign: that of the warm start, unless orthogonal to it (to rounding).
  const double dot = has_warm ? x.dot(warm->normalized()) : 0.0;
  if (std::abs(dot) > 1e-11) {
    EXPECT_GT(dot, 0.0);
  } else if (std::abs(dot) < 1e-13) {
    Eigen::Index k = 0;
    x.cwiseAbs().maxCoeff(&k);
    EXPECT_GT(x(k), 0.0);
  }
  if (fallback == Fallback::kNever) {
    EXPECT_FALSE(r.fell_back);
  } else if (fallback == Fallback::kAlways) {
    EXPECT_TRUE(r.fell_back);
  }
  if (!r.fell_back) {
    EXPECT_LE(r.iterations, internal::SmallestEigenpairTuning::kMaxSolves);
    EXPECT_LE(r.factorizations, internal::SmallestEigenpairTuning::kMaxFactorizations);
  }
}

// The warm starts of the brief, each also with its sign flipped half the time.
enum class Warm { kNone, kExact, kClose, kNear, kFar, kOrthogonal, kZero, kNaN };
const char* Name(Warm w) {
  switch (w) {
    case Warm::kNone: return "none";
    case Warm::kExact: return "exact";
    case Warm::kClose: return "1e-6";
    case Warm::kNear: return "1e-3";
    case Warm::kFar: return "random";
    case Warm::kOrthogonal: return "orthogonal";
    case Warm::kZero: return "zero";
    case Warm::kNaN: return "nan";
  }
  return "?";
}

template <int N>
Vec<N> MakeWarm(Warm kind, const Vec<N>& v) {
  std::bernoulli_distribution flip(0.5);
  const double sign = flip(testing::Rng()) ? -1.0 : 1.0;
  std::uniform_real_distribution<double> scale(0.01, 100.0);  // any norm
  const Vec<N> g = Gaussian<N>().normalized();
  switch (kind) {
    case Warm::kNone:
    case Warm::kExact: return sign * scale(testing::Rng()) * v;
    case Warm::kClose: return sign * (v + 1e-6 * g);
    case Warm::kNear: return sign * (v + 1e-3 * g);
    case Warm::kFar: return g;
    case Warm::kOrthogonal: return (g - g.dot(v) * v).normalized();
    case Warm::kZero: return Vec<N>::Zero();
    case Warm::kNaN: {
      Vec<N> out = v;
      out(N / 2) = kNaN;
      return out;
    }
  }
  return v;
}

constexpr Warm kAllWarm[] = {Warm::kNone, Warm::kExact, Warm::kClose, Warm::kNear,
                             Warm::kFar,  Warm::kOrthogonal, Warm::kZero, Warm::kNaN};

template <int N>
Vec<N> SmallestReferenceVector(const Mat<N>& A) {
  const Mat<N> S = A.template selfadjointView<Eigen::Lower>();
  return Eigen::SelfAdjointEigenSolver<Mat<N>>(S).eigenvectors().col(0);
}

// Counts of fallbacks per warm-start kind, for the expectations below.
struct Tally {
  int calls[8] = {};
  int fell_back[8] = {};
  void Add(Warm w, bool fb) {
    ++calls[static_cast<int>(w)];
    fell_back[static_cast<int>(w)] += fb;
  }
  std::string Report() const {
    std::string out;
    for (Warm w : kAllWarm) {
      const int i = static_cast<int>(w);
      if (calls[i]) out += std::string(Name(w)) + " " + std::to_string(fell_back[i]) + "/" +
                           std::to_string(calls[i]) + "  ";
    }
    return out;
  }
};

template <int N>
void RandomSpectra(int trials, Tally* tally) {
  for (int t = 0; t < trials; ++t) {
    const Mat<N> A = WithSpectrum<N>(LogUniformSpectrum<N>(1e-12, 1e3), RandomOrthogonal<N>());
    const Vec<N> v = SmallestReferenceVector<N>(A);
    for (Warm kind : kAllWarm) {
      const Vec<N> warm = MakeWarm<N>(kind, v);
      const Vec<N>* start = kind == Warm::kNone ? nullptr : &warm;
      const SmallestEigenpair<N> r = ComputeSmallestEigenpair<N>(A, start);
      CheckResult<N>(A, start, r, Fallback::kMay,
                     "N=" + std::to_string(N) + " trial " + std::to_string(t) + " warm " + Name(kind));
      tally->Add(kind, r.fell_back);
    }
  }
}

TEST(SymmetricEigen, RandomSpectraSpanning1e12To1e3) {
  Tally t4, t12;
  RandomSpectra<4>(400, &t4);
  RandomSpectra<12>(400, &t12);
  std::printf("fallbacks N=4: %s\nfallbacks N=12: %s\n", t4.Report().c_str(), t12.Report().c_str());
}

}  // namespace
}  // namespace psfm
