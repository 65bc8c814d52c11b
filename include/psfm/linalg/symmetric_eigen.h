// The smallest eigenpair of a small fixed-size symmetric (positive semi-definite
// in practice) matrix, for the inner loop of the bilinear method (Mahamud et al.
// Table IV): per camera the smallest eigenvector of a 12x12 normal matrix, per
// point of a 4x4 one, hundreds of thousands of times a second, each warm-started
// from the previous iterate. Header only, fixed size, no heap allocation.
//
// Fast path: shifted inverse iteration and Rayleigh quotient iteration, on an
// LDLᵀ of A − σI by symmetric elimination without pivoting. The answer is
// certified, never merely approximate. With s = max |a_ij|, tol = 1e-12 s,
// ρ = xᵀAx, |x| = 1, u = 2⁻⁵³, it is returned only when the residual
// |A x − ρ x| ≤ min(tol, 64 N u s) (a few rounding units: the residual bounds
// the angle to the eigenspace) and one of two certificates pins λ_min:
//  (C1) some factorization of A − σI has no negative pivot, with
//       σ − margin ≥ ρ − tol: by Sylvester's law of inertia, applied to the
//       matrix the rounded factors factor exactly (within `margin` of A − σI,
//       Weyl), no eigenvalue lies below ρ − tol;
//  (C2) some factorization of A − τI has at most one negative pivot, so
//       λ₂ ≥ b = τ − margin, and b > ρ: then λ_min ≥ ρ − η²/(b − ρ) by
//       Temple's inequality, with η a bound on the true residual, and
//       η²/(b − ρ) ≤ tol.
// With ρ ≥ λ_min (Courant–Fischer) either gives λ_min ≤ ρ ≤ λ_min + tol, the
// rounding of ρ included: x minimizes xᵀAx over unit vectors to tol, and by the
// residual (Davis–Kahan) lies within angle tol/g of the eigenspace of the
// eigenvalues below λ_min + g + tol, for any g > 0. (C1) needs no gap: a
// repeated or clustered smallest eigenvalue is certified like a simple one,
// with x anywhere in its eigenspace. (C2) needs no warm start within tol: it
// certifies after one step of Rayleigh quotient iteration from a warm start
// 1e-3 away. docs/linalg.md has the argument and the measurements.
//
// Otherwise (a start near another eigenvector, slow convergence, a scale
// beyond 2^±1000...) the dense Eigen::SelfAdjointEigenSolver answers and
// `fell_back` is set. Only the lower triangle of A is read, by both paths.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>

namespace psfm {

// tol = kSmallestEigenpairTolerance · max |a_ij| (lower triangle): the bound on
// the residual and on the Rayleigh quotient's excess over λ_min.
inline constexpr double kSmallestEigenpairTolerance = 1e-12;

template <int N>
struct SmallestEigenpair {
  Eigen::Matrix<double, N, 1> vector;  // unit norm
  double value = 0;        // its Rayleigh quotient: the smallest eigenvalue to tol
  int iterations = 0;      // inverse-iteration solves (0: the warm start was certified as is)
  bool fell_back = false;  // the fast path could not certify; the dense solver answered
  int factorizations = 0;  // LDLᵀ factorizations, those that proved nothing included
  double residual = 0;     // |A vector − value vector|
};

// A symmetric, only its lower triangle read. `warm_start`: optional previous
// vector, any norm; ignored when null, zero or not finite. The result
//  - has Rayleigh quotient ≤ that of the warm start, to the rounding of their
//    difference (about N u |A| |x − w|, far below that of either): if the
//    answer were worse, which only rounding could make it, the warm start is
//    returned instead (as is, residual included);
//  - has a positive dot product with the warm start, or without one (or when
//    orthogonal to it: |dot| ≤ 1e-12, rounding) its largest-magnitude component
//    positive (the first on ties);
//  - is deterministic, and exactly equivariant under scaling A by powers of two
//    and negating the warm start.
// A = 0: every unit vector is exact; returns the warm start (else e₀), no
// fallback. Non-finite A: value and vector NaN, fell_back set.
template <int N>
SmallestEigenpair<N> ComputeSmallestEigenpair(const Eigen::Matrix<double, N, N>& A,
                                              const Eigen::Matrix<double, N, 1>* warm_start = nullptr);

// ---- implementation --------------------------------------------------------

#if defined(__clang__)
#define PSFM_INTERNAL_UNROLL _Pragma("unroll 16")
#elif defined(__GNUC__)
#define PSFM_INTERNAL_UNROLL _Pragma("GCC unroll 16")
#else
#define PSFM_INTERNAL_UNROLL
#endif

namespace internal {

inline constexpr double kUnitRoundoff = std::numeric_limits<double>::epsilon() / 2;

// Below this |x · warm| the sign of the dot product is rounding.
inline constexpr double kSignThreshold = 1e-12;

// 2^e for -1022 <= e <= 1023, exactly, without a library call.
inline double PowerOfTwo(int e) {
  const std::uint64_t bits = static_cast<std::uint64_t>(e + 1023) << 52;
  double out;
  std::memcpy(&out, &bits, sizeof out);
  return out;
}

// e with x = f 2^e, f in [0.5, 1), for a positive normal x.
inline int BinaryExponent(double x) {
  std::uint64_t bits;
  std::memcpy(&bits, &x, sizeof bits);
  return static_cast<int>((bits >> 52) & 0x7ff) - 1022;
}

// B = S − σI = L D Lᵀ by symmetric elimination without pivoting (L unit lower
// triangular, D diagonal of any signs), reading the lower triangle of S. The
// rounded factors are the exact factors of B + ΔB with ‖ΔB‖₂ ≤ margin() =
// 1.1 N (N + 5) u max_i Σ_k l_ik² |d_k|: the LU backward error γ |L||D||Lᵀ|
// (N + 5 covers the rounded reciprocal pivots) bounded entrywise by
// Cauchy–Schwarz, times N for the 2-norm. So by Sylvester's law of inertia and
// Weyl's inequality, with k negative pivots, λ_k(S) < σ + margin and
// λ_{k+1}(S) > σ − margin. For σ below λ_min the bound is ≈ 1.1 N (N + 5) u
// (s + |σ|): 2.5e-14 (s + |σ|) at N = 12.
template <int N>
class ShiftedLdlt {
 public:
  using Matrix = Eigen::Matrix<double, N, N>;
  using Vector = Eigen::Matrix<double, N, 1>;

  // False (no information) when a pivot other than the last is zero or a value
  // is not finite. A zero last pivot is replaced by u (1 + |σ|), within margin().
  bool Factor(const Matrix& S, double shift) {
    shift_ = shift;
    double* w = w_;
    const double* s = S.data();
    PSFM_INTERNAL_UNROLL
    for (int j = 0; j < N; ++j) {
      PSFM_INTERNAL_UNROLL
      for (int i = j; i < N; ++i) w[i + N * j] = s[i + N * j];
      w[j + N * j] -= shift;
    }
    double growth[N] = {};  // Σ_k l_ik² |d_k|
    double replaced = 0.0;
    int negative = 0;
    // Right-looking: column k keeps its unscaled values d_k l_ik during its
    // rank-one update of the trailing lower triangle, then is scaled.
    PSFM_INTERNAL_UNROLL
    for (int k = 0; k < N; ++k) {
      double d = w[k + N * k];
      if (d < 0.0) {
        ++negative;
      } else if (!(d > 0.0)) {
        if (!(d == 0.0) || k < N - 1) return false;
        d = replaced = kUnitRoundoff * (1.0 + std::abs(shift));
      }
      const double inv = 1.0 / d;
      inv_d_[k] = inv;
      growth[k] += std::abs(d);
      PSFM_INTERNAL_UNROLL
      for (int j = k + 1; j < N; ++j) {
        const double l = w[j + N * k] * inv;
        PSFM_INTERNAL_UNROLL
        for (int i = j; i < N; ++i) w[i + N * j] -= w[i + N * k] * l;
      }
      PSFM_INTERNAL_UNROLL
      for (int i = k + 1; i < N; ++i) {
        const double l = w[i + N * k] * inv;
        growth[i] += std::abs(l * w[i + N * k]);
        w[i + N * k] = l;
      }
    }
    double g = 0.0;
    for (int i = 0; i < N; ++i) g = std::max(g, growth[i]);
    if (!(g < std::numeric_limits<double>::infinity())) return false;
    margin_ = 1.1 * N * (N + 5) * kUnitRoundoff * g + replaced;
    negative_ = negative;
    return true;
  }

  // (L D Lᵀ)⁻¹ b, after a successful Factor.
  Vector Solve(const Vector& b) const {
    Vector z = b;
    const double* w = w_;
    PSFM_INTERNAL_UNROLL
    for (int k = 0; k < N; ++k) {
      const double zk = z[k];
      PSFM_INTERNAL_UNROLL
      for (int i = k + 1; i < N; ++i) z[i] -= w[i + N * k] * zk;
    }
    PSFM_INTERNAL_UNROLL
    for (int k = 0; k < N; ++k) z[k] *= inv_d_[k];
    PSFM_INTERNAL_UNROLL
    for (int k = N - 1; k >= 0; --k) {
      double t = z[k];
      PSFM_INTERNAL_UNROLL
      for (int i = k + 1; i < N; ++i) t -= w[i + N * k] * z[i];
      z[k] = t;
    }
    return z;
  }

  double shift() const { return shift_; }
  int negative_pivots() const { return negative_; }
  double margin() const { return margin_; }

 private:
  double w_[N * N];  // strictly lower part: L; the rest is scratch
  double inv_d_[N];
  double shift_ = 0.0;
  double margin_ = 0.0;
  int negative_ = 0;
};

// S x for a full (symmetric) S, unrolled: Eigen's product takes the general
// matrix-vector path at N = 12, at twice the cost.
template <int N>
Eigen::Matrix<double, N, 1> Multiply(const Eigen::Matrix<double, N, N>& S,
                                     const Eigen::Matrix<double, N, 1>& x) {
  Eigen::Matrix<double, N, 1> y;
  const double* s = S.data();
  PSFM_INTERNAL_UNROLL
  for (int i = 0; i < N; ++i) y[i] = s[i] * x[0];
  PSFM_INTERNAL_UNROLL
  for (int j = 1; j < N; ++j) {
    const double xj = x[j];
    PSFM_INTERNAL_UNROLL
    for (int i = 0; i < N; ++i) y[i] += s[i + N * j] * xj;
  }
  return y;
}

// A fixed, generic start vector: no zero component, no structure.
template <int N>
Eigen::Matrix<double, N, 1> DeterministicStartVector() {
  Eigen::Matrix<double, N, 1> v;
  std::uint64_t state = 0x2545F4914F6CDD1Dull;
  for (int i = 0; i < N; ++i) {
    state = state * 6364136223846793005ull + 1442695040888963407ull;
    v[i] = 0.5 + static_cast<double>(state >> 11) * (1.0 / 9007199254740992.0);  // [0.5, 1.5)
    if (i % 2 == 1) v[i] = -v[i];
  }
  return v.normalized();
}

// Tuning of the fast path (docs/linalg.md has the measurements).
struct SmallestEigenpairTuning {
  // Beyond these the dense solver is cheaper than going on.
  static constexpr int kMaxFactorizations = 6;
  static constexpr int kMaxSolves = 10;
  // Step again with the same factors while the residual contracts by this at
  // least: for a shift below λ₁; for one above (Rayleigh quotient iteration,
  // where factors at the new ρ converge faster).
  static constexpr double kStepAgainBelow = 0.05;
  static constexpr double kStepAgainAbove = 0.01;
  // A Rayleigh quotient step contracting less than this starts from far away.
  static constexpr double kRayleighSlow = 0.5;
  // Gap λ₂ − λ₁, relative to s, assumed until the iteration has measured one.
  static constexpr double kInitialGap = 1e-2;
  // The cold shift, times tol: below λ₁ for any positive semi-definite matrix,
  // rounding included (its λ_min ≥ −N u s ≫ −tol/4).
  static constexpr double kColdShift = -0.25;
  // The weight of the generic vector mixed into a far iterate.
  static constexpr double kMix = 1e-6;
  // The residual to reach, in units of N u s: well above the rounding floor of
  // a computed residual (about N u s), well below tol.
  static constexpr double kResidualUlps = 64;
};

}  // namespace internal

template <int N>
SmallestEigenpair<N> ComputeSmallestEigenpair(const Eigen::Matrix<double, N, N>& A,
                                              const Eigen::Matrix<double, N, 1>* warm_start) {
  static_assert(N >= 1, "fixed sizes only");
  using Matrix = Eigen::Matrix<double, N, N>;
  using Vector = Eigen::Matrix<double, N, 1>;
  using Tuning = internal::SmallestEigenpairTuning;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  constexpr double u = internal::kUnitRoundoff;

  SmallestEigenpair<N> out;

  // s over the lower triangle; `probe` turns NaN if any entry is not finite.
  // One accumulator per row: no serial dependency chain over the N² entries.
  double row_max[N] = {}, row_probe[N] = {};
  const double* a = A.data();
  PSFM_INTERNAL_UNROLL
  for (int j = 0; j < N; ++j) {
    PSFM_INTERNAL_UNROLL
    for (int i = j; i < N; ++i) {
      row_probe[i] += a[i + N * j] * 0.0;
      row_max[i] = std::max(row_max[i], std::abs(a[i + N * j]));
    }
  }
  double amax = 0.0, probe = 0.0;
  for (int i = 0; i < N; ++i) {
    amax = std::max(amax, row_max[i]);
    probe += row_probe[i];
  }

  Vector w = Vector::Zero();  // the warm start, unit
  bool has_warm = false;
  if (warm_start) {
    double wmax = 0.0, wprobe = 0.0;
    for (int i = 0; i < N; ++i) {
      wprobe += (*warm_start)[i] * 0.0;
      wmax = std::max(wmax, std::abs((*warm_start)[i]));
    }
    if (wprobe == 0.0 && wmax > 0.0) {
      w = *warm_start / wmax;  // max |w_i| = 1: no overflow, even for a subnormal wmax
      w *= 1.0 / w.norm();
      has_warm = true;
    }
  }
  auto apply_sign = [&](Vector* x) {
    const double d = has_warm ? x->dot(w) : 0.0;
    if (d < -internal::kSignThreshold) {
      *x = -*x;
    } else if (!(d > internal::kSignThreshold)) {
      Eigen::Index k = 0;
      x->cwiseAbs().maxCoeff(&k);
      if ((*x)[k] < 0.0) *x = -*x;
    }
  };

  if (!(probe == 0.0)) {
    out.vector.setConstant(kNaN);
    out.value = out.residual = kNaN;
    out.fell_back = true;
    return out;
  }
  if (amax == 0.0) {
    out.vector = has_warm ? w : Vector::Unit(0);
    return out;
  }

  // S = 2^-e A with max |s_ij| in [0.5, 1): exact, and nothing below overflows.
  const int e = amax >= std::numeric_limits<double>::min() ? internal::BinaryExponent(amax) : -2000;
  const bool scalable = e > -1000 && e < 1000;
  const double down = scalable ? internal::PowerOfTwo(-e) : 1.0;
  const double up = scalable ? internal::PowerOfTwo(e) : 1.0;
  Matrix S;
  PSFM_INTERNAL_UNROLL
  for (int j = 0; j < N; ++j) {
    PSFM_INTERNAL_UNROLL
    for (int i = j; i < N; ++i) S(i, j) = S(j, i) = a[i + N * j] * down;
  }
  const double s = amax * down;
  const double tol = kSmallestEigenpairTolerance * s;
  // The residual bounds the angle to the eigenspace (≤ η / gap), so it is held
  // to a few rounding units rather than to tol: a looser residual would let a
  // warm start that is merely close be returned unchanged, and an iteration
  // built on these steps (the bilinear method) stall short of its optimum.
  const double residual_tol = std::min(tol, Tuning::kResidualUlps * N * u * s);
  // The rounding of ρ = xᵀSx for a computed unit x (|x|² = 1 ± (N + 2)u); a
  // bound on the true residual of x from the computed one; the margin of a
  // factorization of S − σI with σ below λ_min (Σ_k l_ik² d_k ≈ s_ii − σ).
  auto rho_error = [&](double r) { return 1.1 * u * (2.0 * N * N * s + (N + 2) * std::abs(r)); };
  auto residual_bound = [&](double r, double e_) {
    return e_ * (1.0 + (N + 2) * u) + 1.1 * (N + 1) * u * (N * s + std::abs(r));
  };
  auto margin_bound = [&](double sigma) { return 1.2 * N * (N + 5) * u * (s + std::abs(sigma)); };

  Vector x = w, Sx;
  double rho = 0.0, eta = kInf;
  auto evaluate = [&]() {
    Sx = internal::Multiply<N>(S, x);
    rho = x.dot(Sx);
    eta = (Sx - rho * x).norm();
  };
  double rho_warm = kInf, eta_warm = kInf;
  if (has_warm) {
    evaluate();
    rho_warm = rho;
    eta_warm = eta;
  }

  // What the factorizations so far prove: λ₁ ≥ lower1 and λ₂ ≥ lower2 (the
  // certificates). For choosing shifts: the lowest shifts that gave at least
  // one and at least two negative pivots (λ₁, resp. λ₂, lie below them, to
  // rounding), and the highest that gave none.
  double lower1 = -kInf, lower2 = -kInf;
  double above1 = kInf, above2 = kInf, below1 = -kInf;
  // factors[current]: the one to step with (at most one negative pivot);
  // factors[below]: the highest shift with none, kept since stepping with it
  // always converges to λ₁ and never raises ρ, unlike shifts above λ₁.
  internal::ShiftedLdlt<N> factors[2];
  int current = -1, below = -1;
  bool fresh = false;        // factors[current] not yet used for a step
  double contraction = 0.0;  // of the residual in the last step
  double gap = Tuning::kInitialGap * s;
  int solves = 0, factorizations = 0;
  bool cold_tried = false, rqi_failed = false, ok = scalable;

  // λ₁ pinned to tol by (C1), or by (C2), Temple's inequality.
  auto value_certified = [&]() {
    const double er = rho_error(rho);
    if (lower1 >= rho - tol + er) return true;
    const double room = lower2 - rho - er;  // λ₂ − ρ ≥ room for the true ρ
    if (!(room > 0.0)) return false;
    const double r = residual_bound(rho, eta);
    return er + r * r / room <= tol;
  };
  // Factors S − σI and records what it proves; the number of negative pivots,
  // −1 when it proves nothing.
  auto factor = [&](double sigma) {
    const int slot = below == 0 || (below < 0 && current == 0) ? 1 : 0;
    if (current == slot) current = below;
    ++factorizations;
    internal::ShiftedLdlt<N>& f = factors[slot];
    if (!f.Factor(S, sigma)) return -1;
    const int negative = f.negative_pivots();
    const double proven = sigma - f.margin();
    if (negative == 0) {
      lower1 = std::max(lower1, proven);
      if (sigma >= below1) {
        below1 = sigma;
        below = slot;
      }
    }
    if (negative <= 1) lower2 = std::max(lower2, proven);
    if (negative >= 1) above1 = std::min(above1, sigma);
    if (negative >= 2) above2 = std::min(above2, sigma);
    // Inverse iteration on it goes to λ₁, or, from above λ₁, perhaps to λ₂.
    if (negative == 0 || (negative == 1 && !rqi_failed)) {
      current = slot;
      fresh = true;
    }
    return negative;
  };
  // One inverse step; measures the contraction and from it the gap.
  auto step = [&]() {
    const Vector y = factors[current].Solve(x);
    const double ny = y.norm();
    ++solves;
    fresh = false;
    if (!(ny > 0.0 && ny < kInf)) return false;
    const double eta_old = eta;
    x = y * (1.0 / ny);
    evaluate();
    contraction = eta_old < kInf ? eta / eta_old : 0.0;
    const double tau = factors[current].shift();
    if (eta > 1e3 * u * s && contraction > 0.0 && contraction < 1.0) {
      // η_new/η_old ≈ |λ₁ − τ| / (λ₂ − τ) with λ₁ ≈ ρ_new.
      gap = std::max(tau - rho + std::abs(rho - tau) / contraction, 1e3 * u * s);
    }
    // A shift above λ₁ that leaves ρ above it converges to another eigenvalue,
    // and one that contracts slowly is far from λ₁: from here on only shifts
    // below λ₁.
    if (factors[current].negative_pivots() == 1 &&
        (rho > tau || contraction > Tuning::kRayleighSlow)) {
      if (rho > tau) current = below;
      rqi_failed = true;
    }
    return true;
  };
  // From below: S − σI with σ = −tol/4 is positive definite for a positive
  // semi-definite S, and a near-null S, like the bilinear normal matrices,
  // converges in a step or two.
  auto cold = [&]() {
    cold_tried = true;
    if (factor(Tuning::kColdShift * tol) != 0) return;
    // An iterate gets a trace of a generic vector (1e-6: it moves little within
    // a repeated eigenspace), lest it be exactly orthogonal to the answer:
    // inverse iteration amplifies a component, it cannot create one.
    if (has_warm || solves > 0) {
      const Vector v = internal::DeterministicStartVector<N>();
      x += (x.dot(v) < 0.0 ? -Tuning::kMix : Tuning::kMix) * v;  // |x ± kMix v| ≥ 1
      x.normalize();
      evaluate();
    }
  };

  if (!has_warm) {
    x = internal::DeterministicStartVector<N>();
    evaluate();
    if (ok) cold();
  }
  while (ok) {
    if (eta <= residual_tol && value_certified()) break;
    if (solves >= Tuning::kMaxSolves) {
      ok = false;
      break;
    }
    // Step again with the same factors while they converge fast; else factor
    // anew, at the first useful shift of those below.
    if (current >= 0 &&
        (fresh || (eta > residual_tol && contraction <= (factors[current].negative_pivots() == 0
                                                    ? Tuning::kStepAgainBelow
                                                    : Tuning::kStepAgainAbove)))) {
      ok = step();
      continue;
    }
    if (factorizations >= Tuning::kMaxFactorizations) {
      ok = false;
      break;
    }
    // ρ − δ, the largest shift that certifies by (C1), if the predicted excess
    // ρ − λ₁ ≈ η²/gap is below it: one factorization proves λ₁ > ρ − δ.
    const double delta = tol - 2.0 * rho_error(rho) - margin_bound(rho);
    if (delta > 0.0 && eta * eta <= 0.5 * delta * gap && rho - delta < above1 &&
        rho - delta > below1) {
      if (factor(rho - delta) != 0) gap = std::min(gap, eta * eta / delta);  // it was not
      continue;
    }
    // ρ: Rayleigh quotient iteration, cubic, and with one negative pivot a lower
    // bound on λ₂ for (C2). Not once it found two eigenvalues below ρ (λ₂ is
    // then close to λ₁, or x far) or led elsewhere.
    if (!rqi_failed && rho < above2 && !(current >= 0 && factors[current].shift() == rho)) {
      const int negative = factor(rho);
      rqi_failed = negative < 0 || negative >= 2;
      continue;
    }
    // Below λ₁: ρ − η once x is near the smallest eigenspace (even a repeated
    // one, where ρ lies above two eigenvalues), or the cold shift for a
    // positive semi-definite S; the higher converges faster.
    const double safe = rho - std::max(eta, 0.25 * tol);
    const double cold_shift = Tuning::kColdShift * tol;
    const bool cold_useful = !cold_tried && cold_shift < above1;
    if (cold_useful && cold_shift >= safe) {
      cold();
      continue;
    }
    if (safe < above1 && safe > below1) {
      factor(safe);
      continue;
    }
    if (cold_useful) {
      cold();
      continue;
    }
    if (current >= 0) {
      ok = step();
      continue;
    }
    ok = false;
  }

  if (!ok) {
    out.fell_back = true;
    Eigen::SelfAdjointEigenSolver<Matrix> dense(S, Eigen::ComputeEigenvectors);
    if (dense.info() == Eigen::Success && dense.eigenvectors().col(0).allFinite()) {
      x = dense.eigenvectors().col(0).normalized();
      evaluate();
    } else {
      x.setConstant(kNaN);
      rho = eta = kNaN;
    }
  }
  // Never worse than the warm start. The computed ρ carry errors up to
  // rho_error (≈ 3N²u s), far more than the excess of a warm start close to
  // the answer, so when they do not decide, the sign of the difference comes
  // from (xᵀSx |w|² − wᵀSw |x|²) / |w|² = (x − w)ᵀ (S − ρ_w I) (x + w) + O(u²):
  // accurate to about N u s |x − w|, whatever the norms of x and w.
  if (has_warm && x != w && !(rho < rho_warm - rho_error(rho) - rho_error(rho_warm))) {
    bool warm_better = !(rho == rho);  // NaN: the warm start
    if (!warm_better) {
      const Vector plus = x + w;
      const double d = (x - w).dot(internal::Multiply<N>(S, plus) - rho_warm * plus);
      warm_better = d > 0.0;
    }
    if (warm_better) {
      x = w;
      rho = rho_warm;
      eta = eta_warm;
    }
  }
  apply_sign(&x);
  out.vector = x;
  out.value = rho * up;
  out.residual = eta * up;
  out.iterations = solves;
  out.factorizations = factorizations;
  return out;
}

// The bilinear method's two sizes (Table IV: the 12 × 12 camera step, the
// 4 × 4 point step) are compiled once, in src/linalg/symmetric_eigen.cc: the
// unrolled solver is among the costliest templates to compile (about 10 s a
// size with GCC 12 at -O3), and every translation unit that called it paid
// that again (docs/building.md). Other sizes still instantiate here.
extern template SmallestEigenpair<4> ComputeSmallestEigenpair<4>(const Eigen::Matrix<double, 4, 4>&,
                                                                 const Eigen::Matrix<double, 4, 1>*);
extern template SmallestEigenpair<12> ComputeSmallestEigenpair<12>(
    const Eigen::Matrix<double, 12, 12>&, const Eigen::Matrix<double, 12, 1>*);

}  // namespace psfm

#undef PSFM_INTERNAL_UNROLL
