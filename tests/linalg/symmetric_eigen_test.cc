#include "psfm/linalg/symmetric_eigen.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

#include "support/dense_reference.h"
#include "support/test_support.h"

namespace psfm {
namespace {

template <int N>
using Mat = Eigen::Matrix<double, N, N>;
template <int N>
using Vec = Eigen::Matrix<double, N, 1>;
// The references (Eigen's dense solver, QR) are dynamic-size and compiled in
// tests/support (dense_reference.h): instantiated here, they took most of this
// file's compile time in GCC (docs/building.md).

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
  return testing::OrthonormalColumns(G);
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

enum class Fallback { kNever, kMay };

template <int N>
double MaxAbsLower(const Mat<N>& A) {
  return A.template triangularView<Eigen::Lower>().toDenseMatrix().cwiseAbs().maxCoeff();
}

template <int N>
double RayleighQuotient(const Mat<N>& A, const Vec<N>& x) {
  const Mat<N> S = A.template selfadjointView<Eigen::Lower>();
  return x.dot(S * x) / x.squaredNorm();
}

// A result at any size: CheckResult's body is compiled once, not once a size
// (each fixed-size copy cost GCC seconds of template instantiation).
struct Outcome {
  VecX vector;
  double value, residual;
  int iterations, factorizations;
  bool fell_back;
};

// Every property the header promises, against Eigen's dense solver.
void CheckOutcome(const MatX& A, const VecX* warm, const Outcome& r, Fallback fallback,
                  const std::string& what) {
  SCOPED_TRACE(what);
  const int N = static_cast<int>(A.rows());
  const MatX S = A.selfadjointView<Eigen::Lower>();
  const testing::DenseEigen reference = testing::ReferenceSymmetricEigen(S);
  const VecX& lambda = reference.values;
  const double s = A.triangularView<Eigen::Lower>().toDenseMatrix().cwiseAbs().maxCoeff();
  const double norm2 = lambda.cwiseAbs().maxCoeff();
  const VecX& x = r.vector;
  ASSERT_TRUE(x.allFinite());
  EXPECT_NEAR(x.norm(), 1.0, 1e-14);

  // Exact: a residual of a few rounding units (64 N u s), λ_min to tol, and the
  // value is x's Rayleigh quotient.
  const double eta = (S * x - r.value * x).norm();
  EXPECT_LE(eta, 1.01 * 64 * N * kUnit * s + 8 * N * kUnit * norm2)
      << "fell back " << r.fell_back << ", " << r.iterations << " solves, " << r.factorizations
      << " factorizations, eigenvalues " << lambda.transpose();
  EXPECT_NEAR(r.value, lambda(0), 1e-12 * norm2);
  EXPECT_NEAR(r.value, x.dot(S * x) / x.squaredNorm(), 8 * N * kUnit * norm2);
  EXPECT_NEAR(r.residual, eta, 8 * N * kUnit * norm2);

  // In the smallest eigenspace: for every split k of the spectrum with a
  // meaningful bound, x's component outside the first k eigenvectors is at most
  // η / (λ_{k+1} − ρ) (Davis–Kahan), plus the reference's own error.
  for (int k = 1; k < N; ++k) {
    if (!(lambda(k) > r.value)) continue;
    const double bound = eta / (lambda(k) - r.value) +
                         20.0 * N * kUnit * norm2 / std::max(lambda(k) - lambda(k - 1), 1e-300);
    if (bound > 0.1) continue;
    const MatX V = reference.vectors.leftCols(k);
    const double outside = (x - V * (V.transpose() * x)).norm();
    EXPECT_LE(outside, bound) << "split " << k << " gap " << lambda(k) - lambda(k - 1);
  }

  const bool has_warm = warm && warm->allFinite() && warm->cwiseAbs().maxCoeff() > 0;
  if (has_warm) {  // never worse than the warm start, and on its side
    const double warm_rho = warm->dot(S * *warm) / warm->squaredNorm();
    EXPECT_LE(x.dot(S * x) / x.squaredNorm(), warm_rho + 8 * N * kUnit * norm2);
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
  }
  if (!r.fell_back) {
    EXPECT_LE(r.iterations, internal::SmallestEigenpairTuning::kMaxSolves);
    EXPECT_LE(r.factorizations, internal::SmallestEigenpairTuning::kMaxFactorizations);
  }
}

template <int N>
void CheckResult(const Mat<N>& A, const Vec<N>* warm, const SmallestEigenpair<N>& r,
                 Fallback fallback, const std::string& what) {
  const VecX w = warm ? VecX(*warm) : VecX();
  CheckOutcome(A, warm ? &w : nullptr,
               {r.vector, r.value, r.residual, r.iterations, r.factorizations, r.fell_back},
               fallback, what);
}

// The warm starts: none, exact, 1e-6 and 1e-3 away (sign flipped half the time,
// any norm), random, orthogonal to the answer, zero, NaN.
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
  return testing::ReferenceSymmetricEigen(S).vectors.col(0);
}

// Counts of fallbacks per warm-start kind, for the expectations below.
struct Tally {
  int calls[8] = {};
  int fell_back[8] = {};
  void Add(Warm w, bool fb) {
    ++calls[static_cast<int>(w)];
    fell_back[static_cast<int>(w)] += fb;
  }
  int Count(Warm w) const { return fell_back[static_cast<int>(w)]; }
  double Rate(Warm w) const {
    const int i = static_cast<int>(w);
    return calls[i] ? static_cast<double>(fell_back[i]) / calls[i] : 0.0;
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

// Runs every warm-start kind on A; zero and NaN warm starts must give exactly
// the cold result (they are ignored).
template <int N>
void RunAllWarmStarts(const Mat<N>& A, const std::string& what, Tally* tally,
                      Fallback (*expected)(Warm) = nullptr) {
  const Vec<N> v = SmallestReferenceVector<N>(A);
  const SmallestEigenpair<N> cold = ComputeSmallestEigenpair<N>(A);
  for (Warm kind : kAllWarm) {
    const Vec<N> warm = MakeWarm<N>(kind, v);
    const Vec<N>* start = kind == Warm::kNone ? nullptr : &warm;
    const SmallestEigenpair<N> r = kind == Warm::kNone ? cold : ComputeSmallestEigenpair<N>(A, start);
    CheckResult<N>(A, start, r, expected ? expected(kind) : Fallback::kMay,
                   "N=" + std::to_string(N) + " " + what + " warm " + Name(kind));
    if (kind == Warm::kZero || kind == Warm::kNaN) {
      EXPECT_EQ(r.vector, cold.vector) << what;
      EXPECT_EQ(r.value, cold.value) << what;
    }
    if (kind == Warm::kExact && !r.fell_back) {  // certified as it is: returned unchanged
      EXPECT_EQ(r.iterations, 0) << what;
      EXPECT_LT((r.vector - warm.normalized()).norm(), 1e-15) << what;
    }
    tally->Add(kind, r.fell_back);
  }
}

TEST(SymmetricEigen, RandomSpectraSpanning1e12To1e3) {
  Tally t4, t12;
  for (int t = 0; t < 400; ++t) {
    const std::string what = "trial " + std::to_string(t);
    RunAllWarmStarts<4>(WithSpectrum<4>(LogUniformSpectrum<4>(1e-12, 1e3), RandomOrthogonal<4>()),
                        what, &t4);
    RunAllWarmStarts<12>(
        WithSpectrum<12>(LogUniformSpectrum<12>(1e-12, 1e3), RandomOrthogonal<12>()), what, &t12);
  }
  // Close warm starts never need the dense solver; a cold start or a far one
  // rarely (λ₂/λ₁ near 1 with λ₁ far from 0: slow inverse iteration from below).
  for (const Tally* t : {&t4, &t12}) {
    EXPECT_EQ(t->Count(Warm::kExact), 0) << t->Report();
    EXPECT_LE(t->Rate(Warm::kClose), 0.01) << t->Report();
    EXPECT_LE(t->Rate(Warm::kNear), 0.02) << t->Report();
    EXPECT_LE(t->Rate(Warm::kNone), 0.05) << t->Report();
    EXPECT_LE(t->Rate(Warm::kFar), 0.05) << t->Report();
    EXPECT_LE(t->Rate(Warm::kOrthogonal), 0.4) << t->Report();
  }
  std::printf("fallbacks N=4: %s\nfallbacks N=12: %s\n", t4.Report().c_str(), t12.Report().c_str());
}

// The matrices of the bilinear method: sums of rank-one terms with a near-null
// direction. Never a fallback, whatever the start.
Fallback NeverFallsBack(Warm) { return Fallback::kNever; }

template <int N>
void NearNullMatrices() {
  Tally tally;
  for (double relative : {0.0, 1e-16, 1e-14, 1e-12, 1e-10, 1e-6}) {
    for (int t = 0; t < 50; ++t) {
      Vec<N> null;
      const Mat<N> A = NearNull<N>(relative, &null);
      RunAllWarmStarts<N>(A, "relative " + std::to_string(relative) + " trial " + std::to_string(t),
                          &tally, NeverFallsBack);
      const Vec<N> v = SmallestReferenceVector<N>(A);
      EXPECT_GT(std::abs(v.dot(null)), 1.0 - 1e-6);
    }
  }
  std::printf("near-null N=%d: %s\n", N, tally.Report().c_str());
}

TEST(SymmetricEigen, BilinearLikeNormalMatricesNeverFallBack) {
  NearNullMatrices<4>();
  NearNullMatrices<12>();
}

// Integer entries: A = BᵀB is exact and singular, λ_min = 0 exactly.
template <int N>
void ExactlySingular() {
  std::uniform_int_distribution<int> entry(-3, 3);
  for (int t = 0; t < 100; ++t) {
    Eigen::Matrix<double, N - 1, N> B;
    for (int i = 0; i < B.size(); ++i) B.data()[i] = entry(testing::Rng());
    const Mat<N> A = B.transpose() * B;
    if (A.cwiseAbs().maxCoeff() == 0) continue;
    const Vec<N> v = SmallestReferenceVector<N>(A);
    for (Warm kind : {Warm::kNone, Warm::kExact, Warm::kClose, Warm::kNear, Warm::kFar}) {
      const Vec<N> warm = MakeWarm<N>(kind, v);
      const Vec<N>* start = kind == Warm::kNone ? nullptr : &warm;
      const SmallestEigenpair<N> r = ComputeSmallestEigenpair<N>(A, start);
      CheckResult<N>(A, start, r, Fallback::kMay, "singular trial " + std::to_string(t) + " " + Name(kind));
      EXPECT_LE(std::abs(r.value), 1e-12 * A.cwiseAbs().maxCoeff());
      EXPECT_LE((A * r.vector).norm(), 1.01e-12 * A.cwiseAbs().maxCoeff());
      // Rank N − 2 (a repeated zero) is possible with small integers: still certified.
      EXPECT_FALSE(r.fell_back) << "trial " << t << " " << Name(kind);
    }
  }
  // A diagonal with a zero, permuted.
  Vec<N> d = Vec<N>::LinSpaced(0.0, 1.0);
  const SmallestEigenpair<N> r = ComputeSmallestEigenpair<N>(Mat<N>(d.reverse().asDiagonal()));
  EXPECT_FALSE(r.fell_back);
  EXPECT_LE(r.value, 1e-20);
  EXPECT_LT((r.vector - Vec<N>::Unit(N - 1)).norm(), 1e-10);
}

TEST(SymmetricEigen, ExactlySingularMatricesAreCertified) {
  ExactlySingular<4>();
  ExactlySingular<12>();
}

// λ₁ = … = λ_m: any unit vector of the eigenspace is a minimizer. The
// certificate (PD of A − (ρ − δ)I) needs no gap, so no fallback from a start
// near the eigenspace, and the result stays next to the start's projection
// (every shift below λ₁ scales the eigenspace components alike, up to the
// rounding-level split of the computed eigenvalues): no jump.
template <int N>
void Repeated(int multiplicity) {
  for (double mu : {0.0, 1e-6, 1e-2, 0.5}) {
    for (int t = 0; t < 50; ++t) {
      Vec<N> spectrum = LogUniformSpectrum<N>(2 * mu + 1e-3, 1.0);
      spectrum.head(multiplicity).setConstant(mu);
      const Mat<N> Q = RandomOrthogonal<N>();
      const Mat<N> A = WithSpectrum<N>(spectrum, Q);
      const Eigen::Matrix<double, N, Eigen::Dynamic> V = Q.leftCols(multiplicity);
      Eigen::VectorXd c = Eigen::VectorXd::Zero(multiplicity);
      for (int i = 0; i < multiplicity; ++i) c(i) = Gaussian<N>()(0);
      const Vec<N> in_space = (V * c).normalized();
      const std::string what = "multiplicity " + std::to_string(multiplicity) + " mu " +
                               std::to_string(mu) + " trial " + std::to_string(t);
      for (Warm kind : {Warm::kExact, Warm::kClose, Warm::kNear}) {
        const Vec<N> warm = MakeWarm<N>(kind, in_space);
        const SmallestEigenpair<N> r = ComputeSmallestEigenpair<N>(A, &warm);
        CheckResult<N>(A, &warm, r, Fallback::kNever, what + " " + Name(kind));
        const Vec<N> projected = (V * (V.transpose() * warm)).normalized();
        // Within the eigenspace the computed eigenvalues differ by rounding
        // (1e-16), which a shift 1e-13 below them turns into a drift of 1e-3
        // per step: small, but not nothing.
        EXPECT_LT((r.vector - projected).norm(), 1e-2) << what << " " << Name(kind);
      }
      const SmallestEigenpair<N> cold = ComputeSmallestEigenpair<N>(A);
      CheckResult<N>(A, nullptr, cold, mu == 0.0 ? Fallback::kNever : Fallback::kMay, what + " cold");
    }
  }
}

TEST(SymmetricEigen, RepeatedSmallestEigenvalueIsCertifiedInItsEigenspace) {
  Repeated<4>(2);
  Repeated<4>(3);
  Repeated<12>(2);
  Repeated<12>(3);
}

// λ₂ − λ₁ = 1e-10 |A|: from near v₁ it converges to v₁ (the gap is 200 tol);
// from exactly v₂, an eigenvector whose eigenvalue is not the smallest beyond
// tol, it cannot certify and falls back.
template <int N>
void NearRepeated() {
  for (int t = 0; t < 50; ++t) {
    Vec<N> spectrum = LogUniformSpectrum<N>(1e-3, 1.0);
    const double mu = t % 2 ? 1e-3 : 0.0;
    spectrum(0) = mu;
    spectrum(1) = mu + 1e-10;
    const Mat<N> Q = RandomOrthogonal<N>();
    const Mat<N> A = WithSpectrum<N>(spectrum, Q);
    const std::string what = "near-repeated trial " + std::to_string(t);
    const Vec<N> v1 = SmallestReferenceVector<N>(A);
    for (Warm kind : {Warm::kExact, Warm::kClose}) {
      const Vec<N> warm = MakeWarm<N>(kind, v1);
      const SmallestEigenpair<N> r = ComputeSmallestEigenpair<N>(A, &warm);
      CheckResult<N>(A, &warm, r, Fallback::kNever, what + " " + Name(kind));
      EXPECT_GT(std::abs(r.vector.dot(v1)), 1.0 - 1e-6) << what;
    }
    const Mat<N> S = A;
    const Vec<N> v2 = testing::ReferenceSymmetricEigen(S).vectors.col(1);
    const SmallestEigenpair<N> r = ComputeSmallestEigenpair<N>(A, &v2);
    CheckResult<N>(A, &v2, r, Fallback::kMay, what + " from v2");
    const SmallestEigenpair<N> cold = ComputeSmallestEigenpair<N>(A);
    CheckResult<N>(A, nullptr, cold, Fallback::kMay, what + " cold");
  }
}

TEST(SymmetricEigen, NearRepeatedSmallestEigenvalue) {
  NearRepeated<4>();
  NearRepeated<12>();
}

// Indefinite input: a close warm start is still certified (Rayleigh quotient
// iteration and both certificates hold for any symmetric matrix); from cold,
// the shift below λ₁ of a positive semi-definite matrix fails, and the shifts
// that follow, or the dense solver, answer.
template <int N>
void Indefinite() {
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  for (int t = 0; t < 100; ++t) {
    Vec<N> spectrum;
    for (int i = 0; i < N; ++i) spectrum(i) = uniform(testing::Rng());
    spectrum(0) = -1.5;  // well below the rest, and negative
    const Mat<N> A = WithSpectrum<N>(spectrum, RandomOrthogonal<N>());
    const Vec<N> v = SmallestReferenceVector<N>(A);
    const std::string what = "indefinite trial " + std::to_string(t);
    for (Warm kind : {Warm::kExact, Warm::kClose, Warm::kNear}) {
      const Vec<N> warm = MakeWarm<N>(kind, v);
      CheckResult<N>(A, &warm, ComputeSmallestEigenpair<N>(A, &warm), Fallback::kNever,
                     what + " " + Name(kind));
    }
    CheckResult<N>(A, nullptr, ComputeSmallestEigenpair<N>(A), Fallback::kMay, what + " cold");
  }
}

TEST(SymmetricEigen, IndefiniteInput) {
  Indefinite<4>();
  Indefinite<12>();
}

TEST(SymmetricEigen, ZeroMatrixReturnsTheWarmStartExactly) {
  const Vec<12> warm = -3.0 * Vec<12>::LinSpaced(1.0, 2.0);
  const SmallestEigenpair<12> r = ComputeSmallestEigenpair<12>(Mat<12>::Zero(), &warm);
  EXPECT_FALSE(r.fell_back);
  EXPECT_EQ(r.value, 0.0);
  EXPECT_EQ(r.iterations, 0);
  EXPECT_LT((r.vector - warm.normalized()).norm(), 1e-15);
  const SmallestEigenpair<4> cold = ComputeSmallestEigenpair<4>(Mat<4>::Zero());
  EXPECT_EQ(cold.vector, Vec<4>::Unit(0));
  EXPECT_EQ(cold.value, 0.0);
}

TEST(SymmetricEigen, NonFiniteMatrixFallsBackToNaN) {
  const Mat<4> A = WithSpectrum<4>(Vec<4>(1e-3, 1, 2, 3), RandomOrthogonal<4>());
  for (double bad : {kNaN, std::numeric_limits<double>::infinity()}) {
    Mat<4> B = A;
    B(2, 1) = bad;  // lower triangle
    const Vec<4> warm = Vec<4>::Ones();
    const SmallestEigenpair<4> r = ComputeSmallestEigenpair<4>(B, &warm);
    EXPECT_TRUE(r.fell_back);
    EXPECT_TRUE(std::isnan(r.value));
    EXPECT_FALSE(r.vector.allFinite());
  }
}

// Only the lower triangle is read: garbage (NaN included) above the diagonal
// changes nothing, bit for bit.
TEST(SymmetricEigen, ReadsOnlyTheLowerTriangle) {
  const Mat<12> A = NearNull<12>(1e-13);
  const Vec<12> warm = SmallestReferenceVector<12>(A) + 1e-4 * Gaussian<12>();
  Mat<12> B = A;
  for (int j = 1; j < 12; ++j)
    for (int i = 0; i < j; ++i) B(i, j) = (i + j) % 3 ? Gaussian<1>()(0) : kNaN;
  for (const Vec<12>* start : {static_cast<const Vec<12>*>(nullptr), &warm}) {
    const SmallestEigenpair<12> a = ComputeSmallestEigenpair<12>(A, start);
    const SmallestEigenpair<12> b = ComputeSmallestEigenpair<12>(B, start);
    EXPECT_EQ(a.vector, b.vector);
    EXPECT_EQ(a.value, b.value);
    EXPECT_FALSE(b.fell_back);
  }
  // Also through the dense fallback (a scale beyond the exact scaling's range).
  Mat<4> C = 1e305 * WithSpectrum<4>(Vec<4>(-1, 1, 2, 3), RandomOrthogonal<4>());
  Mat<4> D = C;
  D(0, 3) = kNaN;
  const SmallestEigenpair<4> c = ComputeSmallestEigenpair<4>(C), d = ComputeSmallestEigenpair<4>(D);
  EXPECT_TRUE(d.fell_back);
  EXPECT_EQ(c.vector, d.vector);
  EXPECT_EQ(c.value, d.value);
}

// Deterministic; exact under scaling by powers of two (the kernel works on
// 2^-e A); the warm start's norm is irrelevant and its sign is followed.
TEST(SymmetricEigen, DeterministicScaleAndSignEquivariant) {
  for (int t = 0; t < 50; ++t) {
    const Mat<12> A = NearNull<12>(1e-9);
    const Vec<12> warm = SmallestReferenceVector<12>(A) + 1e-3 * Gaussian<12>();
    const SmallestEigenpair<12> r = ComputeSmallestEigenpair<12>(A, &warm);
    const SmallestEigenpair<12> again = ComputeSmallestEigenpair<12>(A, &warm);
    EXPECT_EQ(r.vector, again.vector);
    EXPECT_EQ(r.value, again.value);
    for (int k : {-200, -7, 9, 300}) {
      const Mat<12> B = std::ldexp(1.0, k) * A;
      const Vec<12> w = std::ldexp(1.0, -k / 2) * warm;
      const SmallestEigenpair<12> scaled = ComputeSmallestEigenpair<12>(B, &w);
      EXPECT_EQ(scaled.vector, r.vector) << k;
      EXPECT_EQ(scaled.value, std::ldexp(r.value, k)) << k;
    }
    const Vec<12> flipped = -warm;
    const SmallestEigenpair<12> negative = ComputeSmallestEigenpair<12>(A, &flipped);
    EXPECT_EQ(negative.vector, -r.vector);
    EXPECT_EQ(negative.value, r.value);
  }
  // Beyond the exponent range of the exact scaling: the dense solver, still right.
  const Mat<4> A = NearNull<4>(1e-6);
  for (double scale : {1e-305, 1e305}) {
    const Mat<4> B = scale * A;
    const SmallestEigenpair<4> r = ComputeSmallestEigenpair<4>(B);
    EXPECT_TRUE(r.fell_back);
    EXPECT_LT(std::min((r.vector - SmallestReferenceVector<4>(A)).norm(),
                       (r.vector + SmallestReferenceVector<4>(A)).norm()),
              1e-6);
  }
}

// The Rayleigh quotient never exceeds the warm start's, even when the warm start
// is already exact and the two differ by far less than the rounding of either:
// checked in extended precision, RQ(x) − RQ(w) = [(x − w)ᵀA(x + w) − RQ(w)
// (x − w)ᵀ(x + w)] / |x|² (no cancellation between ρ and |x|² − 1).
template <int N>
long double ExactRayleighDifference(const Mat<N>& A, const Vec<N>& x, const Vec<N>& w) {
  long double d = 0, dn = 0, nx = 0, nw = 0, rw = 0;
  for (int i = 0; i < N; ++i) {
    const long double minus = static_cast<long double>(x(i)) - w(i);
    const long double plus = static_cast<long double>(x(i)) + w(i);
    dn += minus * plus;
    nx += static_cast<long double>(x(i)) * x(i);
    nw += static_cast<long double>(w(i)) * w(i);
    for (int j = 0; j < N; ++j) {
      const long double a = A(std::max(i, j), std::min(i, j));
      d += minus * a * (static_cast<long double>(x(j)) + w(j));
      rw += static_cast<long double>(w(i)) * a * w(j);
    }
  }
  return (d - rw / nw * dn) / nx;
}

template <int N>
void NeverWorseThanTheWarmStart() {
  for (int t = 0; t < 200; ++t) {
    const Mat<N> A = t % 2 ? NearNull<N>(1e-12)
                           : WithSpectrum<N>(LogUniformSpectrum<N>(1e-12, 1e3), RandomOrthogonal<N>());
    const Mat<N> S = A.template selfadjointView<Eigen::Lower>();
    const double s = MaxAbsLower<N>(A);
    const Vec<N> v = SmallestReferenceVector<N>(A);
    for (double size : {0.0, 1e-12, 1e-9, 1e-6}) {
      const Vec<N> warm = (v + size * Gaussian<N>()).normalized();
      const SmallestEigenpair<N> r = ComputeSmallestEigenpair<N>(A, &warm);
      const long double d = ExactRayleighDifference<N>(A, r.vector, warm);
      // The rounding of the kernel's decision, and that of its own normalization
      // of the warm start (first order in the warm start's residual).
      const double eta_warm = (S * warm - RayleighQuotient<N>(A, warm) * warm).norm();
      EXPECT_LE(d, 8.0 * N * kUnit * (s * (r.vector - warm).norm() + eta_warm))
          << "trial " << t << " size " << size << " |x - w| " << (r.vector - warm).norm();
    }
  }
}

TEST(SymmetricEigen, NeverWorseThanTheWarmStart) {
  NeverWorseThanTheWarmStart<4>();
  NeverWorseThanTheWarmStart<12>();
}

// Generic in N: other sizes work too.
template <int N>
void OtherSize() {
  Tally tally;
  for (int t = 0; t < 100; ++t) {
    RunAllWarmStarts<N>(WithSpectrum<N>(LogUniformSpectrum<N>(1e-9, 1.0), RandomOrthogonal<N>()),
                        "trial " + std::to_string(t), &tally);
    RunAllWarmStarts<N>(NearNull<N>(1e-14), "near-null trial " + std::to_string(t), &tally);
  }
  EXPECT_LE(tally.Rate(Warm::kClose), 0.02) << tally.Report();
}

TEST(SymmetricEigen, OtherSizes) {
  OtherSize<1>();
  OtherSize<2>();
  OtherSize<3>();
  OtherSize<6>();
  OtherSize<16>();
}

// The kernel of the certificate: the number of negative pivots is the number
// of eigenvalues below the shift (Sylvester), with the stated backward-error
// margin.
template <int N>
void Inertia() {
  for (int t = 0; t < 100; ++t) {
    Vec<N> spectrum;
    std::uniform_real_distribution<double> uniform(-1.0, 1.0);
    for (int i = 0; i < N; ++i) spectrum(i) = uniform(testing::Rng());
    std::sort(spectrum.data(), spectrum.data() + N);
    const Mat<N> A = WithSpectrum<N>(spectrum, RandomOrthogonal<N>());
    for (int k = 0; k <= N; ++k) {
      const double lo = k == 0 ? -2.0 : spectrum(k - 1), hi = k == N ? 2.0 : spectrum(k);
      if (hi - lo < 1e-3) continue;
      const double shift = 0.5 * (lo + hi);
      internal::ShiftedLdlt<N> f;
      if (!f.Factor(A, shift)) continue;  // a zero pivot: no information, not an error
      if (f.margin() > 0.25 * (hi - lo)) continue;  // growth: the count is not certified
      EXPECT_EQ(f.negative_pivots(), k) << "trial " << t << " shift " << shift;
      if (k == 0) {
        EXPECT_LE(f.margin(), 1.2 * N * (N + 5) * kUnit * (A.cwiseAbs().maxCoeff() + std::abs(shift)));
      }
      Mat<N> B = A;
      B.diagonal().array() -= shift;
      const Vec<N> b = Gaussian<N>();
      const Vec<N> y = f.Solve(b);
      EXPECT_LT((B * y - b).norm(), 1e-10 * b.norm() * (1 + y.norm()));
    }
  }
}

TEST(SymmetricEigen, LdltInertiaCountsTheEigenvaluesBelowTheShift) {
  Inertia<4>();
  Inertia<12>();
}

}  // namespace
}  // namespace psfm
