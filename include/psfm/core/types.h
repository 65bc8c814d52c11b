// Eigen aliases used throughout psfm. Conventions: docs/conventions.md.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>  // cross(), homogeneous(): used everywhere
#include <Eigen/StdVector>

namespace psfm {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat3 = Eigen::Matrix3d;
using Mat4 = Eigen::Matrix4d;
using Mat34 = Eigen::Matrix<double, 3, 4>;
using Mat12 = Eigen::Matrix<double, 12, 12>;
using VecX = Eigen::VectorXd;
using MatX = Eigen::MatrixXd;
// 4 x N homogeneous points, one column a point.
using Points4 = Eigen::Matrix<double, 4, Eigen::Dynamic>;
using Points3 = Eigen::Matrix<double, 3, Eigen::Dynamic>;

// Fixed-size vectorizable Eigen types in std::vector need the aligned allocator.
template <typename T>
using AlignedVector = std::vector<T, Eigen::aligned_allocator<T>>;
using Cameras = AlignedVector<Mat34>;

// Dense indices after validation: frames 0..F-1, tracks 0..N-1.
using FrameIndex = std::int32_t;
using TrackIndex = std::int32_t;

}  // namespace psfm
