#include "softshape/control/saturation.hpp"

#include <algorithm>
#include <cmath>
#include <gtest/gtest.h>
#include <random>

namespace softshape::control {
namespace {

struct Kind {
  SaturationKind kind;
  int p;
};

class SaturationProperties : public ::testing::TestWithParam<Kind> {};

TEST_P(SaturationProperties, OddZeroAtZeroBoundedSlopeInZeroOne) {
  const auto [kind, p] = GetParam();
  EXPECT_EQ(saturate(kind, p, 0.0), 0.0);
  EXPECT_DOUBLE_EQ(saturateDerivative(kind, p, 0.0), 1.0);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> dist(-20.0, 20.0);
  for (int i = 0; i < 2000; ++i) {
    const double y = i < 1000 ? dist(rng) : dist(rng) * 1e-3;
    const double s = saturate(kind, p, y);
    EXPECT_DOUBLE_EQ(saturate(kind, p, -y), -s) << "odd at y = " << y;
    EXPECT_LT(std::abs(s), 1.0 + 1e-15) << y;
    EXPECT_LE(std::abs(s), std::abs(y)) << "|s(y)| <= |y| at y = " << y;
    if (y != 0.0) {
      EXPECT_GT(s * y, 0.0) << "same sign at y = " << y;
    }
    const double ds = saturateDerivative(kind, p, y);
    EXPECT_GE(ds, 0.0) << y;
    EXPECT_LE(ds, 1.0) << y;
    if (std::abs(y) < 5.0) {
      EXPECT_GT(ds, 0.0) << y;
    }
    // derivative against central differences
    const double h = 1e-6;
    const double fd = (saturate(kind, p, y + h) - saturate(kind, p, y - h)) / (2 * h);
    EXPECT_NEAR(ds, fd, 1e-6) << "s'(" << y << ")";
  }
}

TEST_P(SaturationProperties, ScaledVersionKeepsUnitSlopeAndBoundsByInverseScale) {
  const auto [kind, p] = GetParam();
  const double gamma = 50.0;  // e.g. 1/m for δL: saturates at 2 cm
  EXPECT_NEAR(saturateScaled(kind, p, gamma, 1e-9), 1e-9, 1e-15);  // unit slope at 0
  EXPECT_LT(std::abs(saturateScaled(kind, p, gamma, 0.05)), 1.0 / gamma);
  EXPECT_LE(std::abs(saturateScaled(kind, p, gamma, 1e3)), 1.0 / gamma);
  EXPECT_GT(std::abs(saturateScaled(kind, p, gamma, 1e3)), 0.95 / gamma);
  EXPECT_DOUBLE_EQ(saturateScaled(kind, p, gamma, 0.01), saturate(kind, p, 0.5) / gamma);
  EXPECT_DOUBLE_EQ(saturateScaledDerivative(kind, p, gamma, 0.01),
                   saturateDerivative(kind, p, 0.5));
}

INSTANTIATE_TEST_SUITE_P(AllKinds,
                         SaturationProperties,
                         ::testing::Values(Kind{SaturationKind::kTanh, 0},
                                           Kind{SaturationKind::kPolynomial, 1},
                                           Kind{SaturationKind::kPolynomial, 2},
                                           Kind{SaturationKind::kPolynomial, 3},
                                           Kind{SaturationKind::kPolynomial, 8}));

TEST(Saturation, GoldenValues) {
  EXPECT_DOUBLE_EQ(saturate(SaturationKind::kTanh, 0, 0.5), std::tanh(0.5));
  // s_1(y) = y / (1 + |y|)
  EXPECT_DOUBLE_EQ(saturate(SaturationKind::kPolynomial, 1, 3.0), 0.75);
  EXPECT_DOUBLE_EQ(saturate(SaturationKind::kPolynomial, 1, -1.0), -0.5);
  // s_2(y) = y / sqrt(1 + y²)
  EXPECT_DOUBLE_EQ(saturate(SaturationKind::kPolynomial, 2, 0.75), 0.6);
  EXPECT_DOUBLE_EQ(saturate(SaturationKind::kPolynomial, 2, 4.0 / 3.0), 0.8);
  // s_2'(y) = (1 + y²)^{-3/2}
  EXPECT_DOUBLE_EQ(saturateDerivative(SaturationKind::kPolynomial, 2, 0.75), 0.512);
  EXPECT_DOUBLE_EQ(saturateDerivative(SaturationKind::kPolynomial, 1, 1.0), 0.25);
}

TEST(Saturation, PolynomialTendsToClampAsPGrows) {
  double previous_gap = 1.0;
  for (int p : {2, 8, 32, 128, 512}) {
    double gap = 0.0;
    for (double y = -3.0; y <= 3.0; y += 0.01) {
      gap = std::max(
          gap, std::abs(saturate(SaturationKind::kPolynomial, p, y) - std::clamp(y, -1.0, 1.0)));
    }
    EXPECT_LT(gap, previous_gap) << "p = " << p;
    previous_gap = gap;
  }
  // the largest gap is at |y| = 1: 1 − 2^{−1/p} ≈ ln 2 / p
  EXPECT_NEAR(previous_gap, 1.0 - std::pow(2.0, -1.0 / 512.0), 1e-12);
  // no overflow for huge arguments and exponents
  EXPECT_DOUBLE_EQ(saturate(SaturationKind::kPolynomial, 512, 1e300), 1.0);
  EXPECT_GE(saturateDerivative(SaturationKind::kPolynomial, 512, 1e10), 0.0);
}

}  // namespace
}  // namespace softshape::control
