// Derivatives of the dynamics (docs/model.md §5, "Derivatives"): the recursive Newton–Euler pass
// of rnea.hpp on dual numbers, one pass a segment seeding its own coordinates, and the
// forward-dynamics Jacobians built on it.

#include <algorithm>
#include <cmath>
#include <limits>

#include "softshape/core/assert.hpp"
#include "softshape/dynamics/dynamics.hpp"
#include "softshape/dynamics/rnea.hpp"
#include "softshape/math/dual.hpp"
#include "softshape/math/small_dense.hpp"

namespace softshape {
namespace {

// One pass a segment, seeding its own (up to three) coordinates: the pass evaluates that
// segment's local maps in dual numbers and every other segment's in double (rnea.hpp's hints).
constexpr int kWidth = 3;
using Dual = math::Dual<kWidth>;

enum class Seed { kPosition, kVelocity, kAcceleration };

// Coordinates as dual numbers: the seeded segment's coordinate first_index + k of q, q̇ or q̈ gets
// the tangent e_k.
struct PassInput {
  const Model& model;
  const ConstVectorRef& q_;
  const ConstVectorRef& v_;
  const ConstVectorRef& a_;
  Seed seed;
  std::size_t segment;

  [[nodiscard]] Dual coordinate(const ConstVectorRef& x, int j, Seed which) const noexcept {
    const SegmentModel& seg = model.segments[segment];
    const int k = j - seg.first_index;
    if (which == seed && k >= 0 && k < seg.num_coordinates) return Dual::seeded(x[j], k);
    return {x[j]};
  }
  [[nodiscard]] Dual q(int j) const noexcept { return coordinate(q_, j, Seed::kPosition); }
  [[nodiscard]] Dual v(int j) const noexcept { return coordinate(v_, j, Seed::kVelocity); }
  [[nodiscard]] Dual a(int j) const noexcept { return coordinate(a_, j, Seed::kAcceleration); }
  [[nodiscard]] bool active(std::size_t i) const noexcept { return i == segment; }
  [[nodiscard]] static bool tangentsOnly() noexcept { return true; }
};

// Writes the tangents of τ_j into the seeded segment's columns of `out`.
struct TangentOutput {
  Eigen::Ref<MatrixX>& out;
  const SegmentModel& seg;
  void operator()(int j, const Dual& tau) noexcept {
    for (int k = 0; k < seg.num_coordinates; ++k) out(j, seg.first_index + k) = tau.e[k];
  }
};

void derivativeAlong(const Model& model,
                     const ConstVectorRef& q,
                     const ConstVectorRef& v,
                     const ConstVectorRef& a,
                     Seed seed,
                     Eigen::Ref<MatrixX>& out) {
  if (out.size() == 0) return;
  SOFTSHAPE_ASSERT(out.rows() == model.nq && out.cols() == model.nq);
  for (std::size_t i = 0; i < model.segments.size(); ++i) {
    const SegmentModel& seg = model.segments[i];
    if (seg.num_coordinates == 0) continue;
    const PassInput in{model, q, v, a, seed, i};
    TangentOutput sink{out, seg};
    rnea::inverseDynamics<Dual>(model, in, sink);
  }
}

struct PlainInput {
  const ConstVectorRef& q_;
  const ConstVectorRef& v_;
  const ConstVectorRef& a_;
  [[nodiscard]] double q(int j) const noexcept { return q_[j]; }
  [[nodiscard]] double v(int j) const noexcept { return v_[j]; }
  [[nodiscard]] double a(int j) const noexcept { return a_[j]; }
};

}  // namespace

void inverseDynamicsDerivatives(const Model& model,
                                const ConstVectorRef& q,
                                const ConstVectorRef& v,
                                const ConstVectorRef& a,
                                Eigen::Ref<MatrixX> dtau_dq,
                                Eigen::Ref<MatrixX> dtau_dv,
                                Eigen::Ref<MatrixX> dtau_da) {
  SOFTSHAPE_ASSERT(q.size() == model.nq && v.size() == model.nq && a.size() == model.nq);
  derivativeAlong(model, q, v, a, Seed::kPosition, dtau_dq);
  derivativeAlong(model, q, v, a, Seed::kVelocity, dtau_dv);
  derivativeAlong(model, q, v, a, Seed::kAcceleration, dtau_da);
}

void inverseDynamicsRecursive(const Model& model,
                              const ConstVectorRef& q,
                              const ConstVectorRef& v,
                              const ConstVectorRef& a,
                              VectorRef tau) {
  SOFTSHAPE_ASSERT(q.size() == model.nq && v.size() == model.nq && a.size() == model.nq &&
                   tau.size() == model.nq);
  const PlainInput in{q, v, a};
  auto sink = [&tau](int j, double value) { tau[j] = value; };
  rnea::inverseDynamics<double>(model, in, sink);
}

void forwardDynamicsJacobians(const Model& model,
                              Data& data,
                              const ConstVectorRef& q,
                              const ConstVectorRef& v,
                              const ConstVectorRef& tau,
                              Eigen::Ref<MatrixX> dqdd_dq,
                              Eigen::Ref<MatrixX> dqdd_dv,
                              DerivativeMethod method) {
  SOFTSHAPE_ASSERT(dqdd_dq.rows() == model.nq && dqdd_dq.cols() == model.nq);
  velocityJacobian(model, data, q, v, dqdd_dv);  // M, C (and C q̇), G, K q, D q̇ and M = L Lᵀ
  if (method == DerivativeMethod::kCentralDifferences) {
    // Central differences of the C q̇ path (which leaves data.C as velocityJacobian set it).
    data.q_scratch = q;
    for (Index k = 0; k < model.nq; ++k) {
      const double h = 1e-6 * std::max(1.0, std::abs(q[k]));
      data.q_scratch[k] = q[k] + h;
      dqdd_dq.col(k) = forwardDynamics(model, data, data.q_scratch, v, tau);
      data.q_scratch[k] = q[k] - h;
      dqdd_dq.col(k) -= forwardDynamics(model, data, data.q_scratch, v, tau);
      dqdd_dq.col(k) /= 2.0 * h;
      data.q_scratch[k] = q[k];
    }
    forwardDynamics(model, data, q, v, tau);  // leave data at (q, v)
    return;
  }
  if (model.nq > 0 && std::isnan(dqdd_dv(0, 0))) {  // M not positive definite
    dqdd_dq.setConstant(std::numeric_limits<double>::quiet_NaN());
    data.qdd.setConstant(std::numeric_limits<double>::quiet_NaN());
    return;
  }
  // q̈ from the terms velocityJacobian left (C q̇ = C v of the Christoffel matrix)
  data.qdd = tau - data.Cv - data.Dv - data.G - data.Kq;
  math::choleskySolveInPlace(data.M_factor.data(), model.nq, data.qdd.data());
  // ∂q̈/∂q = −M⁻¹ ∂τ/∂q at q̈ (τ = ID(q, q̇, q̈) holds along every perturbation)
  derivativeAlong(model, q, v, data.qdd, Seed::kPosition, dqdd_dq);
  for (Index c = 0; c < model.nq; ++c) {
    math::choleskySolveInPlace(data.M_factor.data(), model.nq, dqdd_dq.col(c).data());
  }
  dqdd_dq = -dqdd_dq;
}

}  // namespace softshape
