#include "softshape/math/so3.hpp"

#include <cmath>
#include <gtest/gtest.h>
#include <random>

#include "softshape_testing.hpp"

namespace softshape::math {
namespace {

TEST(SO3, ExpMatchesEigenAngleAxisAndLogInvertsIt) {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 500; ++i) {
    Vector3 w = testing::uniformVector(rng, 3, -1.0, 1.0);
    const double angle = std::uniform_real_distribution<double>(0.0, 3.1)(rng);
    w = w.normalized() * angle;
    const Matrix3 R = expSO3(w);
    const Matrix3 R_ref = Eigen::AngleAxisd(angle, w.normalized()).toRotationMatrix();
    EXPECT_TRUE(testing::compareMatrices(R, R_ref, 1e-14));
    EXPECT_TRUE(testing::compareMatrices(logSO3(R), w, 1e-12));
  }
}

TEST(SO3, LogAccurateNearIdentityAndNearPi) {
  const Vector3 tiny(1e-12, -2e-12, 3e-13);
  EXPECT_TRUE(testing::compareMatrices(logSO3(expSO3(tiny)), tiny, 1e-24));
  EXPECT_TRUE(testing::compareMatrices(logSO3(Matrix3::Identity()), Vector3::Zero(), 0.0));
  const Vector3 near_pi = Vector3(0.3, -0.4, 0.5).normalized() * (M_PI - 1e-7);
  EXPECT_TRUE(testing::compareMatrices(logSO3(expSO3(near_pi)), near_pi, 1e-8));
}

TEST(SO3, HatVeeRoundTrip) {
  const Vector3 w(0.1, -0.7, 2.0);
  EXPECT_TRUE(testing::compareMatrices(vee(hat(w)), w, 0.0));
  EXPECT_TRUE(
      testing::compareMatrices(hat(w) * Vector3(1, 2, 3), w.cross(Vector3(1, 2, 3)), 1e-15));
}

}  // namespace
}  // namespace softshape::math
