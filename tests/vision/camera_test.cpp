// The camera model: projection against hand-computed pinhole values, the orbit camera's frames
// and signs, rays back through pixels, ray–plane intersection.
#include "softshape/vision/camera.hpp"

#include <cmath>
#include <gtest/gtest.h>
#include <numbers>

namespace softshape::vision {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(Camera, OrbitFromMinusYSeesWorldXToTheRightAndZUp) {
  // On −y looking toward +y (azimuth −90°): +x is to the right, +z up in the image.
  const Camera c = orbitCamera(320, 240, -kPi / 2, 0.0, 0.5, Vector3(0, 0, 0.05), 0.7);
  EXPECT_NEAR((c.center() - Vector3(0, -0.5, 0.05)).norm(), 0.0, 1e-12);
  const auto target = c.project(Vector3(0, 0, 0.05));
  ASSERT_TRUE(target);
  EXPECT_NEAR(target->x(), 159.5, 1e-9);
  EXPECT_NEAR(target->y(), 119.5, 1e-9);
  const auto right = c.project(Vector3(0.01, 0, 0.05));
  const auto up = c.project(Vector3(0, 0, 0.06));
  ASSERT_TRUE(right && up);
  const double f = 160.0 / std::tan(0.35);
  EXPECT_NEAR(right->x() - 159.5, f * 0.01 / 0.5, 1e-9);
  EXPECT_NEAR(up->y() - 119.5, -f * 0.01 / 0.5, 1e-9);
  EXPECT_FALSE(c.project(Vector3(0, -0.6, 0.05)));  // behind the camera
}

TEST(Camera, ProjectionMatchesPinholeByHand) {
  Camera c;
  c.intrinsics = {640, 480, 500.0, 510.0, 320.0, 240.0, {}};
  c.R_cw = Eigen::AngleAxisd(0.3, Vector3(0.2, 1.0, -0.4).normalized()).toRotationMatrix();
  c.t_cw = Vector3(0.02, -0.01, 0.7);
  const Vector3 p(0.05, 0.03, -0.02);
  const Vector3 pc = c.R_cw * p + c.t_cw;
  const auto px = c.project(p);
  ASSERT_TRUE(px);
  EXPECT_NEAR(px->x(), 500.0 * pc.x() / pc.z() + 320.0, 1e-9);
  EXPECT_NEAR(px->y(), 510.0 * pc.y() / pc.z() + 240.0, 1e-9);
  // The ray through that pixel passes through p, also with distortion.
  c.intrinsics.distortion = {-0.12, 0.03, 0.001, -0.0005, 0.0};
  const auto pd = c.project(p);
  ASSERT_TRUE(pd);
  EXPECT_GT((*pd - *px).norm(), 0.02);
  const Vector3 dir = c.rayDirection(*pd);
  const Vector3 expected = (p - c.center()).normalized();
  EXPECT_NEAR((dir - expected).norm(), 0.0, 1e-6);
}

TEST(Camera, RayPlaneIntersectionRecoversAPointOnThePlane) {
  const Camera c = orbitCamera(320, 240, 0.4, 0.3, 0.6, Vector3(0, 0, 0.1), 0.8);
  const Vector3 n = Vector3(0.1, 1.0, 0.2).normalized();
  const Vector3 p0(0.01, 0.0, 0.1);
  const Vector3 onPlane = p0 + 0.03 * n.unitOrthogonal() + 0.02 * n.cross(n.unitOrthogonal());
  const auto px = c.project(onPlane);
  ASSERT_TRUE(px);
  const auto back = intersectPlane(c, *px, p0, n);
  ASSERT_TRUE(back);
  EXPECT_NEAR((*back - onPlane).norm(), 0.0, 1e-9);
}

}  // namespace
}  // namespace softshape::vision
