#pragma once
// Basic numeric types shared by every module. SI units everywhere (docs/conventions.md).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstddef>

namespace softshape {

using Scalar = double;
using Index = Eigen::Index;
using Vector3 = Eigen::Vector3d;
using Matrix3 = Eigen::Matrix3d;
using VectorX = Eigen::VectorXd;
using MatrixX = Eigen::MatrixXd;
using Matrix3X = Eigen::Matrix<double, 3, Eigen::Dynamic>;
using Isometry3 = Eigen::Isometry3d;
using Quaternion = Eigen::Quaterniond;

/// Read-only and writable views accepted by algorithms, so callers can pass blocks and maps.
using VectorRef = Eigen::Ref<VectorX>;
using ConstVectorRef = Eigen::Ref<const VectorX>;

/// Standard gravity [m/s^2].
inline constexpr double kStandardGravity = 9.80665;

}  // namespace softshape
