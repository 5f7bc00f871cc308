#include "softshape/control/sampled_stability.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <string>
#include <unsupported/Eigen/MatrixFunctions>

#include "softshape/dynamics/dynamics.hpp"
#include "softshape/model/data.hpp"

namespace softshape::control {

namespace {

Expected<VectorX> perActuated(const ConstVectorRef& v, int na, const char* name) {
  if (v.size() == na) return VectorX(v);
  if (v.size() == 1) return VectorX(VectorX::Constant(na, v[0]));
  return Error{std::string("sampled PD analysis: ") + name + " has " + std::to_string(v.size()) +
               " entries: expected 1 or " + std::to_string(na) + " (one per actuated coordinate)"};
}

double spectralRadius(const MatrixX& m) {
  const Eigen::EigenSolver<MatrixX> es(m, false);
  return es.eigenvalues().cwiseAbs().maxCoeff();
}

}  // namespace

Expected<SampledLoopAnalysis> analyseSampledPd(const Model& model,
                                               const ConstVectorRef& q_star,
                                               const ConstVectorRef& kp_in,
                                               const ConstVectorRef& kd_in,
                                               double period_s) {
  const int nq = model.nq;
  const int na = model.numActuated();
  if (q_star.size() != nq)
    return Error{"sampled PD analysis: q* has " + std::to_string(q_star.size()) +
                 " entries: expected " + std::to_string(nq)};
  if (!(period_s > 0.0) || !std::isfinite(period_s))
    return Error{"sampled PD analysis: period " + std::to_string(period_s) + " s: expected > 0"};
  auto kp = perActuated(kp_in, na, "K_P");
  if (!kp) return kp.error();
  auto kd = perActuated(kd_in, na, "K_D");
  if (!kd) return kd.error();

  Data data(model);
  const VectorX v0 = VectorX::Zero(nq);
  VectorX tau = computeGravity(model, data, q_star);
  tau += model.stiffness.cwiseProduct(q_star);
  MatrixX fq(nq, nq);
  MatrixX fv(nq, nq);
  forwardDynamicsJacobians(model, data, q_star, v0, tau, fq, fv);
  // ∂q̈/∂τ = M⁻¹ (data holds M's factorisation at q*).
  MatrixX select = MatrixX::Zero(nq, na);
  for (int i = 0; i < na; ++i) select(model.actuated_indices[static_cast<std::size_t>(i)], i) = 1.0;
  const MatrixX minv_s = data.M.ldlt().solve(select);

  const int n = 2 * nq;
  MatrixX a = MatrixX::Zero(n, n);
  a.topRightCorner(nq, nq).setIdentity();
  a.bottomLeftCorner(nq, nq) = fq;
  a.bottomRightCorner(nq, nq) = fv;
  MatrixX b = MatrixX::Zero(n, na);
  b.bottomRows(nq) = minv_s;
  const auto feedback = [&](bool with_kd) {
    MatrixX k = MatrixX::Zero(na, n);
    k.leftCols(nq) = kp->asDiagonal() * select.transpose();
    if (with_kd) k.rightCols(nq) = kd->asDiagonal() * select.transpose();
    return k;
  };
  // Exact zero-order-hold discretisation: exp([[A, B], [0, 0]] T) = [[Φ, Γ], [0, I]].
  MatrixX aug = MatrixX::Zero(n + na, n + na);
  aug.topLeftCorner(n, n) = a * period_s;
  aug.topRightCorner(n, na) = b * period_s;
  const MatrixX e = aug.exp();
  const MatrixX phi = e.topLeftCorner(n, n);
  const MatrixX gamma = e.topRightCorner(n, na);

  SampledLoopAnalysis r;
  r.spectral_radius = spectralRadius(phi - gamma * feedback(true));
  r.spectral_radius_without_kd = spectralRadius(phi - gamma * feedback(false));
  const Eigen::EigenSolver<MatrixX> cont(a - b * feedback(true), false);
  r.continuous_max_real = cont.eigenvalues().real().maxCoeff();
  return r;
}

double maxStableDerivativeGain(double m, double d, double period_s) {
  if (d <= 0.0) return 2.0 * m / period_s;
  const double x = d * period_s / (2.0 * m);
  return d / std::tanh(x);
}

}  // namespace softshape::control
