#include "softshape/kinematics/kinematics.hpp"

#include "softshape/core/isa_dispatch.hpp"

namespace softshape {

using kinematics::SegmentLocal;

namespace {
// vee(A Bᵀ) for the matrices A, B of two parts of a local map's rotation jets (`a`, `b`: the value,
// the rate, the second rate or a gradient entry): only the three entries of A Bᵀ that vee reads.
template <class Tip, class PartA, class PartB>
Vector3 veeOfProduct(const Tip& tip, PartA a, PartB b) noexcept {
  const auto entry = [&](int i, int j) {  // (A Bᵀ)(i, j)
    double s = 0.0;
    for (int c = 0; c < 3; ++c) s += a(tip.R[i][c]) * b(tip.R[j][c]);
    return s;
  };
  return 0.5 *
         Vector3(entry(2, 1) - entry(1, 2), entry(0, 2) - entry(2, 0), entry(1, 0) - entry(0, 1));
}
constexpr auto kValue = [](const auto& j) { return j.v; };
constexpr auto kRate = [](const auto& j) { return j.d; };
}  // namespace

Vector3 segmentCoordinates(const SegmentModel& segment, const ConstVectorRef& q) noexcept {
  Vector3 c = Vector3::Zero();
  for (std::size_t k = 0; k < 3; ++k) {
    if (segment.q_index[k] >= 0) c[static_cast<Index>(k)] = q[segment.q_index[k]];
  }
  return c;
}

namespace kinematics_detail {

void applyMount(
    const Isometry3& mount, Matrix3& R, Vector3& o, const Vector3& w, Vector3& od) noexcept {
  const Vector3 offset = R * mount.translation();
  o += offset;
  od += w.cross(offset);
  R = R * mount.linear();
}

SOFTSHAPE_ISA_CLONES void propagateToTip(const SegmentModel& segment,
                                         const SegmentLocal& tip,
                                         Data& data,
                                         Matrix3& R,
                                         Vector3& o,
                                         Vector3& w,
                                         Vector3& od) noexcept {
  const Matrix3 Rl = tip.rotation();
  const Vector3 tl = tip.translation();
  const Vector3 Rt = R * tl;
  const Vector3 o_tip = o + Rt;
  const Vector3 w_tip = w + R * veeOfProduct(tip, kRate, kValue);  // vee(Ṙ_l R_lᵀ)
  const Vector3 od_tip = od + w.cross(Rt) + R * tip.translationRate();
  for (int k = 0; k < 3; ++k) {
    const int a = segment.q_index[static_cast<std::size_t>(k)];
    if (a < 0) continue;
    const auto gradient = [k](const kinematics::Jet& j) { return j.g[k]; };
    const auto rate_gradient = [k](const kinematics::Jet& j) { return j.dg[k]; };
    const Vector3 wk = R * veeOfProduct(tip, gradient, kValue);
    const Vector3 vk = R * tip.translationGradient(k);
    // d/dt vee(∂R_l/∂q_k R_lᵀ) = vee(∂Ṙ_l/∂q_k R_lᵀ + ∂R_l/∂q_k Ṙ_lᵀ)
    const Vector3 wk_rate = w.cross(wk) + R * (veeOfProduct(tip, rate_gradient, kValue) +
                                               veeOfProduct(tip, gradient, kRate));
    const Vector3 vk_rate = w.cross(vk) + R * tip.translationRateGradient(k);
    data.col_w.col(a) = wk;
    data.col_v.col(a) = vk - wk.cross(o_tip);
    data.col_w_rate.col(a) = wk_rate;
    data.col_v_rate.col(a) = vk_rate - wk_rate.cross(o_tip) - wk.cross(od_tip);
  }
  R = R * Rl;
  o = o_tip;
  w = w_tip;
  od = od_tip;
}

SOFTSHAPE_ISA_CLONES void propagateToTipBias(const SegmentModel& segment,
                                             const kinematics::SegmentLocalRates& tip,
                                             Data& data,
                                             Matrix3& R,
                                             Vector3& o,
                                             Vector3& w,
                                             Vector3& od,
                                             Vector3& Av,
                                             Vector3& Aw) noexcept {
  Matrix3 Rl;
  Vector3 tl;
  Vector3 tl_rate;
  Vector3 tl_acc;  // at zero coordinate acceleration
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) Rl(r, c) = tip.R[r][c].v;
    tl[r] = tip.t[r].v;
    tl_rate[r] = tip.t[r].d;
    tl_acc[r] = tip.t[r].dd;
  }
  const Vector3 Rt = R * tl;
  const Vector3 o_tip = o + Rt;
  // Σ_own col_w q̇ = R vee(Ṙ_l R_lᵀ)
  const Vector3 w_rel = R * veeOfProduct(tip, kRate, kValue);
  const Vector3 Rtd = R * tl_rate;
  const Vector3 od_tip = od + w.cross(Rt) + Rtd;
  for (int k = 0; k < 3; ++k) {
    const int a = segment.q_index[static_cast<std::size_t>(k)];
    if (a < 0) continue;
    Vector3 dt;
    for (int r = 0; r < 3; ++r) dt[r] = tip.t[r].g[k];
    const Vector3 wk = R * veeOfProduct(
                               tip, [k](const kinematics::RateJet& j) { return j.g[k]; }, kValue);
    data.col_w.col(a) = wk;
    data.col_v.col(a) = R * dt - wk.cross(o_tip);
  }
  // Σ_own ċol q̇: d/dt of (R ω_rel, R ṫ − R ω_rel × o_tip) at q̈ = 0 (Ṙ_l Ṙ_lᵀ is symmetric, so
  // vee(R̈_l R_lᵀ) is the relative angular acceleration)
  const Vector3 dAw =
      w.cross(w_rel) + R * veeOfProduct(
                               tip, [](const kinematics::RateJet& j) { return j.dd; }, kValue);
  Aw += dAw;
  Av += w.cross(Rtd) + R * tl_acc - dAw.cross(o_tip) - w_rel.cross(od_tip);
  R = R * Rl;
  o = o_tip;
  w = w + w_rel;
  od = od_tip;
}

}  // namespace kinematics_detail

void forwardKinematics(const Model& model,
                       Data& data,
                       const ConstVectorRef& q,
                       const ConstVectorRef& v) {
  SOFTSHAPE_ASSERT(isConsistent(model, data) && q.size() == model.nq && v.size() == model.nq);
  Matrix3 R = model.base.linear();
  Vector3 o = model.base.translation();
  Vector3 w = Vector3::Zero();
  Vector3 od = Vector3::Zero();
  SegmentLocal tip;
  for (std::size_t i = 0; i < model.segments.size(); ++i) {
    const SegmentModel& seg = model.segments[i];
    kinematics_detail::applyMount(seg.mount, R, o, w, od);
    data.segment_base[i].linear() = R;
    data.segment_base[i].translation() = o;
    data.base_angular_velocity[i] = w;
    data.base_linear_velocity[i] = od;
    kinematics::evaluateSegmentLocal(
        seg.rest_length, 1.0, segmentCoordinates(seg, q), segmentCoordinates(seg, v), tip);
    kinematics_detail::propagateToTip(seg, tip, data, R, o, w, od);
    data.segment_tip[i].linear() = R;
    data.segment_tip[i].translation() = o;
    data.tip_angular_velocity[i] = w;
    data.tip_linear_velocity[i] = od;
  }
}

void forwardKinematics(const Model& model, Data& data, const ConstVectorRef& q) {
  forwardKinematics(model, data, q, VectorX::Zero(model.nq));
}

Isometry3 framePose(
    const Model& model, const Data& data, const ConstVectorRef& q, int segment, double sigma) {
  const auto i = static_cast<std::size_t>(segment);
  const SegmentModel& seg = model.segments[i];
  SegmentLocal local;
  kinematics::evaluateSegmentLocal(
      seg.rest_length, sigma, segmentCoordinates(seg, q), Vector3::Zero(), local);
  Isometry3 T = Isometry3::Identity();
  T.linear() = local.rotation();
  T.translation() = local.translation();
  return data.segment_base[i] * T;
}

void frameJacobian(const Model& model,
                   const Data& data,
                   const ConstVectorRef& q,
                   int segment,
                   double sigma,
                   Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> J) {
  const auto i = static_cast<std::size_t>(segment);
  const SegmentModel& seg = model.segments[i];
  SegmentLocal local;
  kinematics::evaluateSegmentLocal(
      seg.rest_length, sigma, segmentCoordinates(seg, q), Vector3::Zero(), local);
  const Matrix3 Rb = data.segment_base[i].linear();
  const Vector3 p = data.segment_base[i] * local.translation();
  J.setZero();
  for (int a = 0; a < seg.first_index; ++a) {
    J.col(a).head<3>() = data.col_v.col(a) + data.col_w.col(a).cross(p);
    J.col(a).tail<3>() = data.col_w.col(a);
  }
  for (int k = 0; k < 3; ++k) {
    const int a = seg.q_index[static_cast<std::size_t>(k)];
    if (a < 0) continue;
    J.col(a).head<3>() = Rb * local.translationGradient(k);
    J.col(a).tail<3>() = Rb * veeOfProduct(
                                  local, [k](const kinematics::Jet& j) { return j.g[k]; }, kValue);
  }
}

Matrix3X sampleBackbone(const Model& model,
                        const Data& data,
                        const ConstVectorRef& q,
                        int points_per_segment) {
  SOFTSHAPE_DEMAND(points_per_segment >= 1);
  Matrix3X points(3, model.num_segments * points_per_segment + 1);
  points.col(0) = data.segment_base[0].translation();
  Index col = 1;
  for (int i = 0; i < model.num_segments; ++i) {
    for (int k = 1; k <= points_per_segment; ++k) {
      points.col(col++) =
          framePose(model, data, q, i, static_cast<double>(k) / points_per_segment).translation();
    }
  }
  return points;
}

}  // namespace softshape
