#include "softshape/math/so3.hpp"

#include <algorithm>
#include <cmath>

#include "softshape/math/pcc_functions.hpp"

namespace softshape::math {

Matrix3 hat(const Vector3& w) noexcept {
  Matrix3 S;
  S << 0.0, -w.z(), w.y(), w.z(), 0.0, -w.x(), -w.y(), w.x(), 0.0;
  return S;
}

Vector3 vee(const Matrix3& S) noexcept {
  return 0.5 * Vector3(S(2, 1) - S(1, 2), S(0, 2) - S(2, 0), S(1, 0) - S(0, 1));
}

Matrix3 expSO3(const Vector3& w) noexcept {
  const double u = w.squaredNorm();
  // R = I + β(u)[w]× + α(u)[w]×², with the series below the threshold: exact at w = 0.
  const PccFunction a = alpha(u);
  const PccFunction b = beta(u);
  const Matrix3 W = hat(w);
  return Matrix3::Identity() + b.value * W + a.value * W * W;
}

Vector3 logSO3(const Matrix3& R) noexcept {
  // sin θ · axis = vee(R), cos θ = (tr R − 1)/2; θ = atan2 of both is well conditioned except at π.
  const Vector3 s = vee(R);
  const double sin_theta = s.norm();
  const double cos_theta = std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0);
  const double theta = std::atan2(sin_theta, cos_theta);
  if (cos_theta > -0.9) {
    // θ / sin θ = 1/β(θ²): analytic at 0.
    return s / beta(theta * theta).value;
  }
  // Near π: axis from the symmetric part, R + Rᵀ = 2cosθ I + 2(1 − cosθ) n nᵀ.
  const Matrix3 B =
      (0.5 * (R + R.transpose()) - cos_theta * Matrix3::Identity()) / (1.0 - cos_theta);
  Index k = 0;
  B.diagonal().maxCoeff(&k);
  Vector3 n = B.col(k) / std::sqrt(std::max(B(k, k), 1e-300));
  if (n.dot(s) < 0.0) n = -n;  // the sign that matches the skew part
  return theta * n.normalized();
}

}  // namespace softshape::math
