#include <Eigen/Dense>
#include <gtest/gtest.h>
#include <limits>
#include <random>

#include "softshape/actuation/nnls.hpp"
#include "softshape/actuation/tendon_allocator.hpp"

#include "actuation_test_robots.hpp"
#include "softshape_testing.hpp"

namespace softshape {
namespace {

using testing::AllocationCounter;
using testing::polygonOffsets;
using testing::quadrantOffsets;
using testing::segmentWithTendons;

constexpr double kD = 0.02;    // quadrant offset d [m]
constexpr double kFmin = 0.5;  // pretension [N]

Model buildOrDie(const RobotDescription& d) {
  return buildModel(d).value();
}

// Independent reference QP: min |F|² s.t. A F = τ, F ≥ F_min by enumerating every active set (the
// optimum is the min-norm solution on its own free set). Returns false when infeasible.
bool referenceQp(const MatrixX& A, const VectorX& tau, const VectorX& fmin, VectorX& best) {
  const Index n = A.cols();
  double best_norm = std::numeric_limits<double>::infinity();
  for (unsigned mask = 0; mask < (1u << n); ++mask) {
    std::vector<Index> free_idx;
    VectorX F = fmin;
    for (Index j = 0; j < n; ++j)
      if (!(mask & (1u << j))) free_idx.push_back(j);
    VectorX b = tau - A * fmin;
    if (!free_idx.empty()) {
      MatrixX Af(A.rows(), static_cast<Index>(free_idx.size()));
      for (std::size_t c = 0; c < free_idx.size(); ++c)
        Af.col(static_cast<Index>(c)) = A.col(free_idx[c]);
      const VectorX Ff = Af.completeOrthogonalDecomposition().pseudoInverse() * (tau - [&] {
                           VectorX t = VectorX::Zero(A.rows());
                           for (Index j = 0; j < n; ++j)
                             if (mask & (1u << j)) t += A.col(j) * fmin[j];
                           return t;
                         }());
      for (std::size_t c = 0; c < free_idx.size(); ++c) F[free_idx[c]] = Ff[static_cast<Index>(c)];
    }
    if ((A * F - tau).cwiseAbs().maxCoeff() > 1e-9) continue;
    if (((F - fmin).array() < -1e-9).any()) continue;
    if (F.squaredNorm() < best_norm) {
      best_norm = F.squaredNorm();
      best = F;
    }
  }
  return std::isfinite(best_norm);
}

TEST(TendonAllocator, RecognisesLayouts) {
  struct Case {
    std::vector<Eigen::Vector2d> offsets;
    TendonLayout layout;
  };
  const std::vector<Case> cases = {
      {quadrantOffsets(kD), TendonLayout::kQuadrant},
      {polygonOffsets(4, 0.02, 0.0), TendonLayout::kCardinal},
      {{{0, 0.02}, {-0.02, 0}, {0.02, 0}, {0, -0.02}}, TendonLayout::kCardinal},  // any order
      {polygonOffsets(4, 0.02, 0.5), TendonLayout::kSquare},
      {polygonOffsets(5, 0.02, 0.1), TendonLayout::kGeneral},
      {polygonOffsets(3, 0.02, 0.0), TendonLayout::kGeneral},
      {{{0.02, 0.02}, {0.02, -0.02}, {-0.02, 0.02}, {-0.021, -0.02}}, TendonLayout::kGeneral},
  };
  for (const Case& c : cases) {
    TendonAllocator a(buildOrDie(segmentWithTendons(c.offsets, kFmin)));
    ASSERT_EQ(a.numGroups(), 1);
    EXPECT_EQ(a.layout(0), c.layout);
    EXPECT_EQ(a.groupSegment(0), 0);
  }
  // A frozen δL leaves a 2-row problem: general path.
  TendonAllocator frozen(buildOrDie(segmentWithTendons(quadrantOffsets(kD), kFmin, true)));
  EXPECT_EQ(frozen.layout(0), TendonLayout::kGeneral);
}

TEST(TendonAllocator, RejectsBadSetups) {
  RobotDescription d = segmentWithTendons(quadrantOffsets(kD), kFmin);
  d.tendons[2].min_tension = -1.0;
  auto bad = TendonAllocator::create(buildOrDie(d));
  ASSERT_FALSE(bad.hasValue());
  EXPECT_NE(bad.error().message.find("tendons[2].min_tension"), std::string::npos);

  RobotDescription none = testing::sampleChain(2);
  auto no_tendon = TendonAllocator::create(buildOrDie(none));
  ASSERT_FALSE(no_tendon.hasValue());
  EXPECT_NE(no_tendon.error().message.find("no tendon"), std::string::npos);
  EXPECT_THROW(TendonAllocator{buildOrDie(none)}, SetupError);

  AllocatorOptions opts;
  opts.bending_priority = 0.0;
  EXPECT_FALSE(
      TendonAllocator::create(buildOrDie(segmentWithTendons(quadrantOffsets(kD), kFmin)), opts)
          .hasValue());
}

// Property sweep of the closed form: residual, positivity, saturation exactly when predicted by
// the bound on τ_δL (tendon_allocator.hpp), and optimality against a brute-force search over the
// null-space parameter λ (F = F_p + λ n with F_p from an SVD pseudo-inverse).
void sweepSquareLayout(const std::vector<Eigen::Vector2d>& offsets,
                       const std::function<double(double, double)>& tl_max,
                       std::uint64_t seed) {
  const Model model = buildOrDie(segmentWithTendons(offsets, kFmin));
  TendonAllocator alloc(model);
  const MatrixX J = alloc.actuatedJacobian();
  const MatrixX pinv = J.completeOrthogonalDecomposition().pseudoInverse();
  Eigen::JacobiSVD<MatrixX> svd(J, Eigen::ComputeFullV);
  const Eigen::Vector4d null_dir = svd.matrixV().col(3);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> bend(-0.6, 0.6);
  std::uniform_real_distribution<double> elong(-80.0, 5.0);
  VectorX F(4);
  AllocationReport report;
  int saturated = 0;
  for (int trial = 0; trial < 20000; ++trial) {
    Vector3 tau(bend(rng), bend(rng), elong(rng));
    if (trial == 0) tau.setZero();
    if (trial == 1) tau = Vector3(0.0, 0.0, -4.0 * kFmin);  // exactly at the bound
    const AllocationStatus status = alloc.allocate(tau, F, report);
    ASSERT_TRUE(((F.array() - kFmin) >= 0.0).all())
        << "trial " << trial << " F = " << F.transpose();
    const double bound = tl_max(tau.x(), tau.y());
    Vector3 applied = tau;
    if (tau.z() > bound + 1e-12) {
      ASSERT_EQ(status, AllocationStatus::kSaturated) << "trial " << trial;
      EXPECT_EQ(report.saturated_segments, 1u);
      EXPECT_NEAR(report.max_saturation, tau.z() - bound, 1e-9);
      applied.z() = bound;
      ++saturated;
    } else if (tau.z() < bound - 1e-12) {
      ASSERT_EQ(status, AllocationStatus::kOk) << "trial " << trial;
      ASSERT_LE(report.residual, 1e-12) << "trial " << trial;
      EXPECT_EQ(report.saturated_segments, 0u);
    }
    ASSERT_TRUE(testing::compareMatrices(J * F, applied, 1e-12)) << "trial " << trial;
    if (trial % 20 == 0 && applied.z() < bound - 1.0) {  // feasible λ interval wider than the grid
      // Brute force: the best feasible λ on a grid, refined once around the best point.
      const Eigen::Vector4d Fp = pinv * applied;
      double best = std::numeric_limits<double>::infinity();
      double best_lambda = 0.0;
      double lo = -200.0, hi = 200.0;
      for (int pass = 0; pass < 3; ++pass) {
        const int steps = 2000;
        for (int s = 0; s <= steps; ++s) {
          const double lambda = lo + (hi - lo) * s / steps;
          const Eigen::Vector4d Fl = Fp + lambda * null_dir;
          if (((Fl.array() - kFmin) < -1e-9).any()) continue;
          if (Fl.squaredNorm() < best) {
            best = Fl.squaredNorm();
            best_lambda = lambda;
          }
        }
        const double width = (hi - lo) / 1000.0;
        lo = best_lambda - width;
        hi = best_lambda + width;
      }
      ASSERT_TRUE(std::isfinite(best)) << "brute force found no feasible point, trial " << trial;
      EXPECT_LE(F.squaredNorm(), best + 1e-9 * std::max(1.0, best)) << "trial " << trial;
      EXPECT_GE(F.squaredNorm(), best - 1e-6 * std::max(1.0, best)) << "trial " << trial;
    }
  }
  EXPECT_GT(saturated, 100);
  EXPECT_LT(saturated, 19000);
}

TEST(TendonAllocator, QuadrantClosedFormProperties) {
  sweepSquareLayout(
      quadrantOffsets(kD),
      [](double tx, double ty) {
        return -(4.0 * kFmin + std::max(std::abs(tx), std::abs(ty)) / kD);
      },
      11);
}

TEST(TendonAllocator, CardinalClosedFormProperties) {
  const double r = 0.025;
  sweepSquareLayout(
      {{r, 0}, {0, r}, {-r, 0}, {0, -r}},
      [r](double tx, double ty) { return -(4.0 * kFmin + (std::abs(tx) + std::abs(ty)) / r); },
      12);
}

TEST(TendonAllocator, QuadrantGoldenCase) {
  // τ = (0.1, −0.05, −10): T_p,i = (sx τx + sy τy)/(4ρ) − τ_δL/4 = (±1.25 ∓ 0.625) + 2.5.
  TendonAllocator alloc(buildOrDie(segmentWithTendons(quadrantOffsets(kD), kFmin)));
  VectorX F(4);
  AllocationReport report;
  EXPECT_EQ(alloc.allocate(Vector3(0.1, -0.05, -10.0), F, report), AllocationStatus::kOk);
  // Order (+,+), (+,−), (−,+), (−,−): 0.625, 1.875, −1.875, −0.625 plus 2.5; all above F_min so
  // λ=0.
  EXPECT_TRUE(testing::compareMatrices(F, Eigen::Vector4d(3.125, 4.375, 0.625, 1.875), 1e-14));
}

TEST(TendonAllocator, SaturationGivesBendingPriorityAndReports) {
  TendonAllocator alloc(buildOrDie(segmentWithTendons(quadrantOffsets(kD), kFmin)));
  VectorX F(4);
  AllocationReport report;
  // Demand an elongating force (+1 N): tendons cannot push, bending 0.2 N·m must still be met.
  const Vector3 tau(0.2, -0.1, 1.0);
  EXPECT_EQ(alloc.allocate(tau, F, report), AllocationStatus::kSaturated);
  EXPECT_EQ(report.saturated_segments, 1u);
  const double bound = -(4.0 * kFmin + 0.2 / kD);
  EXPECT_NEAR(report.max_saturation, 1.0 - bound, 1e-12);
  const Vector3 achieved = alloc.actuatedJacobian() * F;
  EXPECT_NEAR(achieved.x(), 0.2, 1e-13);
  EXPECT_NEAR(achieved.y(), -0.1, 1e-13);
  EXPECT_NEAR(achieved.z(), bound, 1e-12);
  EXPECT_GE(F.minCoeff(), kFmin);
  EXPECT_NEAR(F.minCoeff(), kFmin, 1e-12);  // at the bound two tendons sit at the pretension
  EXPECT_NEAR(report.residual, 1.0 - bound, 1e-9);
}

TEST(TendonAllocator, InvalidInputGivesPretension) {
  TendonAllocator alloc(buildOrDie(segmentWithTendons(quadrantOffsets(kD), kFmin)));
  VectorX F = VectorX::Constant(4, 7.0);
  AllocationReport report;
  EXPECT_EQ(alloc.allocate(Vector3(std::numeric_limits<double>::quiet_NaN(), 0, -3), F, report),
            AllocationStatus::kInvalidInput);
  EXPECT_TRUE(testing::compareMatrices(F, VectorX::Constant(4, kFmin), 0.0));
}

void sweepGeneral(const RobotDescription& d,
                  std::uint64_t seed,
                  int trials,
                  bool expect_infeasible = true) {
  const Model model = buildOrDie(d);
  TendonAllocator alloc(model);
  ASSERT_EQ(alloc.layout(0), TendonLayout::kGeneral);
  const MatrixX& J = alloc.actuatedJacobian();
  const VectorX fmin = alloc.minTensions();
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> bend(-0.5, 0.5);
  std::uniform_real_distribution<double> elong(-60.0, 2.0);
  VectorX F(alloc.numTendons());
  VectorX ref;
  AllocationReport report;
  int feasible_count = 0;
  int infeasible_count = 0;
  for (int trial = 0; trial < trials; ++trial) {
    VectorX tau(J.rows());
    for (Index r = 0; r < J.rows(); ++r)
      tau[r] = model.isAngle(model.actuated_indices[static_cast<std::size_t>(r)]) ? bend(rng)
                                                                                  : elong(rng);
    const AllocationStatus status = alloc.allocate(tau, F, report);
    ASSERT_TRUE(((F - fmin).array() >= 0.0).all()) << "trial " << trial;
    const bool feasible = referenceQp(J, tau, fmin, ref);
    if (feasible) {
      ++feasible_count;
      ASSERT_EQ(status, AllocationStatus::kOk) << "trial " << trial << " tau " << tau.transpose();
      ASSERT_LE(report.residual, 1e-12) << "trial " << trial;
      ASSERT_TRUE(testing::compareMatrices(F, ref, 1e-8)) << "trial " << trial;
    } else {
      ++infeasible_count;
      ASSERT_EQ(status, AllocationStatus::kInfeasible) << "trial " << trial;
      EXPECT_EQ(report.infeasible_segments, 1u);
      EXPECT_GT(report.residual, 1e-9);
    }
  }
  EXPECT_GT(feasible_count, trials / 4);
  if (expect_infeasible) {
    EXPECT_GT(infeasible_count, 10);
  } else {
    EXPECT_EQ(infeasible_count, 0);  // bending alone is always reachable with pretension
  }
}

TEST(TendonAllocator, GeneralPentagonMatchesReferenceQp) {
  sweepGeneral(segmentWithTendons(polygonOffsets(5, 0.02, 0.3), kFmin), 21, 1500);
}

TEST(TendonAllocator, GeneralSixTendonsUnequalPretension) {
  RobotDescription d = segmentWithTendons(polygonOffsets(6, 0.022, -0.2), kFmin);
  d.tendons[1].min_tension = 1.5;
  d.tendons[4].min_tension = 0.0;
  sweepGeneral(d, 22, 800);
}

TEST(TendonAllocator, GeneralFrozenElongationQuadrant) {
  sweepGeneral(segmentWithTendons(quadrantOffsets(kD), kFmin, true), 23, 3000, false);
}

TEST(TendonAllocator, GeneralThreeTendonsUniqueSolution) {
  sweepGeneral(segmentWithTendons(polygonOffsets(3, 0.02, 0.0), kFmin), 24, 3000);
}

TEST(TendonAllocator, GeneralDuplicateAndEightTendons) {
  std::vector<Eigen::Vector2d> dup = quadrantOffsets(kD);
  dup.push_back(dup[1]);  // two tendons in the same channel
  sweepGeneral(segmentWithTendons(dup, kFmin), 25, 800);
  sweepGeneral(segmentWithTendons(polygonOffsets(8, 0.02, 0.1), kFmin), 26, 150);
}

TEST(TendonAllocator, InfeasibleFallbackKeepsBending) {
  TendonAllocator alloc(buildOrDie(segmentWithTendons(polygonOffsets(5, 0.02, 0.0), kFmin)));
  VectorX F(5);
  AllocationReport report;
  const Vector3 tau(0.1, 0.05, 3.0);  // pushing: impossible
  EXPECT_EQ(alloc.allocate(tau, F, report), AllocationStatus::kInfeasible);
  const Vector3 achieved = alloc.actuatedJacobian() * F;
  EXPECT_NEAR(achieved.x(), 0.1, 1e-3);
  EXPECT_NEAR(achieved.y(), 0.05, 1e-3);
  EXPECT_GE(F.minCoeff(), kFmin);
}

TEST(TendonAllocator, Sv2AllocatesOnActuatedCoordinates) {
  const Model model = buildOrDie(testing::sampleSv2WithDevices());
  TendonAllocator alloc(model);
  ASSERT_EQ(alloc.numActuated(), 3);
  ASSERT_EQ(alloc.numGroups(), 1);
  EXPECT_EQ(alloc.layout(0), TendonLayout::kQuadrant);
  VectorX F(4);
  AllocationReport report;
  const Vector3 tau(0.05, 0.02, -6.0);
  EXPECT_EQ(alloc.allocate(tau, F, report), AllocationStatus::kOk);
  // Full generalised force over q: zero on the passive coordinates.
  const VectorX full = model.tendon_jacobian * F;
  for (std::size_t k = 0; k < model.actuated_indices.size(); ++k)
    EXPECT_NEAR(full[model.actuated_indices[k]], tau[static_cast<Index>(k)], 1e-13);
  for (int u : model.unactuated_indices) EXPECT_EQ(full[u], 0.0);
}

TEST(TendonAllocator, NoHeapAllocationPerTick) {
  for (const RobotDescription& d :
       {testing::sampleSv2WithDevices(), segmentWithTendons(polygonOffsets(5, 0.02, 0.3), kFmin)}) {
    TendonAllocator alloc(buildOrDie(d));
    VectorX F(alloc.numTendons());
    AllocationReport report;
    std::mt19937_64 rng(5);
    std::vector<Vector3> taus;
    for (int i = 0; i < 200; ++i)
      taus.push_back(testing::uniformVector(rng, 3, -0.5, 0.5) + Vector3(0, 0, -5));
    taus.push_back(Vector3(0.2, 0.1, 4.0));  // saturated / infeasible
    AllocationCounter counter;
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(false);
#endif
    int ok = 0;
    for (const Vector3& tau : taus) ok += alloc.allocate(tau, F, report) == AllocationStatus::kOk;
#ifdef EIGEN_RUNTIME_NO_MALLOC
    Eigen::internal::set_is_malloc_allowed(true);
#endif
    EXPECT_EQ(counter.count(), 0u);
    EXPECT_GT(ok, 0);
  }
}

TEST(NnlsSolver, MatchesActiveSetEnumeration) {
  std::mt19937_64 rng(31);
  NnlsSolver solver(6, 5);
  for (int trial = 0; trial < 500; ++trial) {
    const MatrixX E =
        Eigen::Map<const MatrixX>(testing::uniformVector(rng, 30, -1, 1).data(), 6, 5);
    const VectorX f = testing::uniformVector(rng, 6, -1, 1);
    VectorX x(5);
    ASSERT_GE(solver.solve(E, f, x), 0);
    ASSERT_GE(x.minCoeff(), 0.0);
    // KKT: gradient w = Eᵀ(f − E x) ≤ 0 where x = 0 and ≈ 0 where x > 0.
    const VectorX w = E.transpose() * (f - E * x);
    for (Index j = 0; j < 5; ++j) {
      if (x[j] > 0.0) {
        EXPECT_NEAR(w[j], 0.0, 1e-12) << trial;
      } else {
        EXPECT_LE(w[j], 1e-12) << trial;
      }
    }
  }
}

}  // namespace
}  // namespace softshape
