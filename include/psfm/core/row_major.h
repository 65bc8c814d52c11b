// A matrix's entries row after row, as one vector, and back: how psfm lays out
// the unknowns of its linear problems (the DLT's h = [row 0 of H, row 1, …],
// the 12 entries m of a camera M in the bilinear method and bundle adjustment).
#pragma once

#include <Eigen/Core>

namespace psfm {

template <int Rows, int Cols>
Eigen::Matrix<double, Rows * Cols, 1> RowMajorVector(const Eigen::Matrix<double, Rows, Cols>& M) {
  Eigen::Matrix<double, Rows * Cols, 1> v;
  for (int r = 0; r < Rows; ++r) v.template segment<Cols>(Cols * r) = M.row(r).transpose();
  return v;
}

// v: Rows · Cols entries (a fixed-size vector or a column of a dynamic matrix).
template <int Rows, int Cols, typename Derived>
Eigen::Matrix<double, Rows, Cols> FromRowMajor(const Eigen::MatrixBase<Derived>& v) {
  static_assert(Derived::SizeAtCompileTime == Rows * Cols ||
                    Derived::SizeAtCompileTime == Eigen::Dynamic,
                "Rows · Cols entries");
  Eigen::Matrix<double, Rows, Cols> M;
  for (int r = 0; r < Rows; ++r) M.row(r) = v.template segment<Cols>(Cols * r).transpose();
  return M;
}

}  // namespace psfm
