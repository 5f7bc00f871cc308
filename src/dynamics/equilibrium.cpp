#include "softshape/dynamics/equilibrium.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "softshape/dynamics/dynamics.hpp"

namespace softshape {

const char* toString(SolveStatus status) noexcept {
  switch (status) {
    case SolveStatus::kConverged:
      return "converged";
    case SolveStatus::kMaxIterations:
      return "no convergence within the iteration limit";
    case SolveStatus::kSingular:
      return "singular Jacobian";
    case SolveStatus::kOutsideWorkspace:
      return "solution outside the workspace limits";
    case SolveStatus::kInfeasible:
      return "infeasible target";
  }
  return "unknown";
}

namespace {

// Index of the first workspace violation of q, or an empty string.
std::string workspaceViolation(const Model& model, const VectorX& q) {
  const WorkspaceLimits& lim = model.limits;
  const auto per_segment = unpackCoordinates(model, q);
  for (std::size_t i = 0; i < per_segment.size(); ++i) {
    const Vector3& c = per_segment[i];
    const double bend = std::hypot(c[0], c[1]);
    std::ostringstream os;
    if (bend > lim.max_bending) {
      os << model.segments[i].name << ": bending " << bend << " rad exceeds the limit "
         << lim.max_bending << " rad";
      return os.str();
    }
    if (c[2] < lim.min_elongation || c[2] > lim.max_elongation) {
      os << model.segments[i].name << ": elongation " << c[2] << " m outside ["
         << lim.min_elongation << ", " << lim.max_elongation << "] m";
      return os.str();
    }
  }
  return {};
}

// The static stiffness ∂(G + K q)/∂q, exact: ∂τ/∂q of inverse dynamics at rest (q̇ = q̈ = 0).
void staticJacobian(const Model& model, const VectorX& q, MatrixX& out) {
  const VectorX zero = VectorX::Zero(model.nq);
  MatrixX none(0, 0);
  inverseDynamicsDerivatives(model, q, zero, zero, out, none, none);
}

}  // namespace

EquilibriumResult solveEquilibrium(const Model& model,
                                   Data& data,
                                   const ConstVectorRef& tau,
                                   const ConstVectorRef& q0,
                                   const EquilibriumOptions& options) {
  EquilibriumResult result;
  VectorX q = q0;
  auto residual = [&](const VectorX& x) -> VectorX {
    return computeGravity(model, data, x) + model.stiffness.cwiseProduct(x) - tau;
  };
  VectorX r = residual(q);
  MatrixX Jr(model.nq, model.nq);
  for (int it = 0; it < options.max_iterations; ++it) {
    result.iterations = it;
    if (r.norm() < options.tolerance) break;
    staticJacobian(model, q, Jr);
    const Eigen::ColPivHouseholderQR<MatrixX> qr(Jr);
    if (qr.rank() < model.nq) {
      result.status = SolveStatus::kSingular;
      result.q = q;
      result.residual = r.norm();
      result.message =
          "equilibrium: singular Jacobian of G + Kq at iteration " + std::to_string(it);
      return result;
    }
    VectorX step = -qr.solve(r);
    if (step.norm() > options.max_step) step *= options.max_step / step.norm();
    // backtracking on |r|
    double lambda = 1.0;
    VectorX q_new = q + step;
    VectorX r_new = residual(q_new);
    while (r_new.norm() >= r.norm() && lambda > 1e-6) {
      lambda *= 0.5;
      q_new = q + lambda * step;
      r_new = residual(q_new);
    }
    if (r_new.norm() >= r.norm()) break;  // stalled
    q = q_new;
    r = r_new;
  }
  result.q = q;
  result.residual = r.norm();
  if (result.residual < options.tolerance) {
    const std::string violation = workspaceViolation(model, q);
    result.status = violation.empty() ? SolveStatus::kConverged : SolveStatus::kOutsideWorkspace;
    result.message = violation.empty() ? "equilibrium: converged" : "equilibrium: " + violation;
  } else {
    result.status = SolveStatus::kMaxIterations;
    std::ostringstream os;
    os << "equilibrium: residual " << result.residual << " above tolerance " << options.tolerance
       << " after " << result.iterations << " iterations";
    result.message = os.str();
  }
  return result;
}

ReferenceResult solveUnderactuatedReference(const Model& model,
                                            Data& data,
                                            const ConstVectorRef& q_u_target,
                                            const ConstVectorRef& q_a_guess,
                                            const EquilibriumOptions& options,
                                            const std::vector<int>* fixed_actuated) {
  ReferenceResult out;
  const int na = model.numActuated();
  const int nu = model.numUnactuated();
  SOFTSHAPE_DEMAND(q_u_target.size() == nu && q_a_guess.size() == na);
  VectorX q(model.nq);
  for (int i = 0; i < na; ++i)
    q[model.actuated_indices[static_cast<std::size_t>(i)]] = q_a_guess[i];
  for (int i = 0; i < nu; ++i)
    q[model.unactuated_indices[static_cast<std::size_t>(i)]] = q_u_target[i];

  // Free unknowns: actuated coordinates not fixed (default: the δL of actuated segments are fixed).
  std::vector<int> free;
  for (int idx : model.actuated_indices) {
    bool fixed = false;
    if (fixed_actuated != nullptr) {
      fixed =
          std::find(fixed_actuated->begin(), fixed_actuated->end(), idx) != fixed_actuated->end();
    } else {
      fixed = !model.isAngle(idx);
    }
    if (!fixed) free.push_back(idx);
  }
  auto finish = [&](SolveStatus status, const std::string& message) {
    out.status = status;
    out.message = message;
    out.q_bar = q;
    out.q_bar_a.resize(na);
    out.tau_bar_a.resize(na);
    const VectorX& G = computeGravity(model, data, q);
    for (int i = 0; i < na; ++i) {
      const int idx = model.actuated_indices[static_cast<std::size_t>(i)];
      out.q_bar_a[i] = q[idx];
      out.tau_bar_a[i] = G[idx] + model.stiffness[idx] * q[idx];
    }
    return out;
  };
  auto residual = [&](const VectorX& x) -> VectorX {
    const VectorX& G = computeGravity(model, data, x);
    VectorX r(nu);
    for (int i = 0; i < nu; ++i) {
      const int idx = model.unactuated_indices[static_cast<std::size_t>(i)];
      r[i] = G[idx] + model.stiffness[idx] * x[idx];
    }
    return r;
  };
  if (nu == 0) return finish(SolveStatus::kConverged, "reference: fully actuated, q̄ = q̄_a");
  const auto nf = static_cast<Index>(free.size());
  if (nf == 0)
    return finish(SolveStatus::kSingular, "reference: no free actuated coordinate to solve for");

  VectorX r = residual(q);
  MatrixX Jr(nu, nf);
  MatrixX stiffness(model.nq, model.nq);
  // ∂r/∂(free coordinates) at the current q: rows u, columns free of ∂(G + K q)/∂q
  auto residualJacobian = [&]() {
    staticJacobian(model, q, stiffness);
    for (Index k = 0; k < nf; ++k) {
      for (int i = 0; i < nu; ++i) {
        Jr(i, k) = stiffness(model.unactuated_indices[static_cast<std::size_t>(i)],
                             free[static_cast<std::size_t>(k)]);
      }
    }
  };
  for (int it = 0; it < options.max_iterations; ++it) {
    out.iterations = it;
    if (r.norm() < options.tolerance) break;
    residualJacobian();
    const Eigen::CompleteOrthogonalDecomposition<MatrixX> cod(Jr);
    if (cod.rank() < std::min<Index>(nu, nf)) {
      return finish(
          SolveStatus::kSingular,
          "reference: ∂G_u/∂q̄_a is rank deficient: the passive coordinates cannot be steered");
    }
    VectorX step = -cod.solve(r);  // minimum-norm Gauss–Newton step
    if (step.norm() > options.max_step) step *= options.max_step / step.norm();
    double lambda = 1.0;
    VectorX q_new = q;
    VectorX r_new;
    for (;;) {
      q_new = q;
      for (Index k = 0; k < nf; ++k) q_new[free[static_cast<std::size_t>(k)]] += lambda * step[k];
      r_new = residual(q_new);
      if (r_new.norm() < r.norm() || lambda < 1e-6) break;
      lambda *= 0.5;
    }
    if (r_new.norm() >= r.norm()) break;  // stalled: the best reachable residual is above tolerance
    q = q_new;
    r = r_new;
  }
  out.residual = r.norm();
  {
    residualJacobian();
    const Eigen::JacobiSVD<MatrixX> svd(Jr);
    const auto& s = svd.singularValues();
    out.condition = s.size() > 0 && s[s.size() - 1] > 0 ? s[0] / s[s.size() - 1]
                                                        : std::numeric_limits<double>::infinity();
  }
  if (out.residual >= options.tolerance) {
    std::ostringstream os;
    os << "reference: infeasible passive target: the smallest residual |G_u + K_uu q̄_u| reached is "
       << out.residual << " (tolerance " << options.tolerance
       << ") — gravity cannot hold this shape";
    return finish(SolveStatus::kInfeasible, os.str());
  }
  const std::string violation = workspaceViolation(model, q);
  if (!violation.empty()) return finish(SolveStatus::kOutsideWorkspace, "reference: " + violation);
  return finish(SolveStatus::kConverged, "reference: converged");
}

}  // namespace softshape
