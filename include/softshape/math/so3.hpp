#pragma once
// SO(3) helpers: hat/vee, exponential and logarithm (robust at 0 and near π).

#include "softshape/core/types.hpp"

namespace softshape::math {

/// [w]× such that [w]× v = w × v.
Matrix3 hat(const Vector3& w) noexcept;
/// Inverse of hat on the skew part: ((S − Sᵀ)/2)^∨.
Vector3 vee(const Matrix3& S) noexcept;
/// Rodrigues exponential exp([w]×).
Matrix3 expSO3(const Vector3& w) noexcept;
/// Rotation vector ω with exp([ω]×) = R, |ω| in [0, π]. Accurate near the identity and near π.
Vector3 logSO3(const Matrix3& R) noexcept;

}  // namespace softshape::math
