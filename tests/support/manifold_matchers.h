// For EXPECT_THAT_MANIFOLD_INVARIANTS_HOLD (ceres/manifold_test_utils.h) in
// psfm's tests: the macro names its matchers unqualified, and they live in
// ceres::, so they are brought into namespace psfm once here.
#pragma once

#include <ceres/manifold_test_utils.h>

namespace psfm {

using ceres::HasCorrectMinusJacobianAt;
using ceres::HasCorrectPlusJacobianAt;
using ceres::HasCorrectRightMultiplyByPlusJacobianAt;
using ceres::MinusPlusIsIdentityAt;
using ceres::MinusPlusJacobianIsIdentityAt;
using ceres::PlusMinusIsIdentityAt;
using ceres::XMinusXIsZeroAt;
using ceres::XPlusZeroIsXAt;

}  // namespace psfm
