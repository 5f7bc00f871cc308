#include "softshape/actuation/tendon_allocator.hpp"

#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

namespace softshape {
namespace {

std::string segmentName(const Model& model, int i) {
  return "segments[" + std::to_string(i) + "] '" +
         model.segments[static_cast<std::size_t>(i)].name + "'";
}

std::string where(const Model& model) {
  return model.source.empty() ? std::string("robot") : model.source;
}

AllocationStatus worse(AllocationStatus a, AllocationStatus b) noexcept {
  return static_cast<int>(a) > static_cast<int>(b) ? a : b;
}

}  // namespace

Expected<TendonAllocator> TendonAllocator::create(const Model& model,
                                                  const AllocatorOptions& options) {
  return build(model, options);
}

TendonAllocator::TendonAllocator(const Model& model, const AllocatorOptions& options)
    : TendonAllocator(build(model, options).value()) {}

Expected<TendonAllocator> TendonAllocator::build(const Model& model,
                                                 const AllocatorOptions& options) {
  const std::string src = where(model);
  if (!(options.layout_tolerance > 0.0 && options.layout_tolerance < 1e-2))
    return Error{"allocator options: layout_tolerance " + std::to_string(options.layout_tolerance) +
                 ": expected in (0, 1e-2)"};
  if (!(options.bending_priority >= 1.0 && std::isfinite(options.bending_priority)))
    return Error{"allocator options: bending_priority " + std::to_string(options.bending_priority) +
                 ": expected finite and >= 1"};
  const auto& tendons = model.tendons;
  const Index nt = static_cast<Index>(tendons.size());
  if (model.tendon_jacobian.rows() != model.nq || model.tendon_jacobian.cols() != nt)
    return Error{src + ": tendon_jacobian is " + std::to_string(model.tendon_jacobian.rows()) +
                 "x" + std::to_string(model.tendon_jacobian.cols()) + ": expected nq x tendons"};

  TendonAllocator a;
  a.options_ = options;
  a.num_tendons_ = static_cast<int>(nt);
  a.num_actuated_ = model.numActuated();
  a.min_tension_.resize(nt);
  for (Index j = 0; j < nt; ++j) {
    const double fmin = tendons[static_cast<std::size_t>(j)].min_tension;
    if (!std::isfinite(fmin) || fmin < 0.0)
      return Error{src + ": tendons[" + std::to_string(j) + "].min_tension: value " +
                   std::to_string(fmin) + " N: expected finite and >= 0 N"};
    a.min_tension_[j] = fmin;
  }
  std::vector<int> position(static_cast<std::size_t>(model.nq), -1);
  a.jacobian_.resize(a.num_actuated_, nt);
  for (int k = 0; k < a.num_actuated_; ++k) {
    const int qi = model.actuated_indices[static_cast<std::size_t>(k)];
    position[static_cast<std::size_t>(qi)] = k;
    a.jacobian_.row(k) = model.tendon_jacobian.row(qi);
  }

  for (int i = 0; i < model.num_segments; ++i) {
    const SegmentModel& seg = model.segments[static_cast<std::size_t>(i)];
    Group g;
    g.segment = i;
    for (Index j = 0; j < nt; ++j)
      if (tendons[static_cast<std::size_t>(j)].segment == i)
        g.tendons.push_back(static_cast<int>(j));
    if (!seg.actuated) {
      if (!g.tendons.empty())
        return Error{src + ": " + segmentName(model, i) +
                     " is passive but tendons end at it: expected tendons on actuated segments"};
      continue;
    }
    if (seg.num_coordinates == 0) continue;
    if (g.tendons.empty())
      return Error{src + ": " + segmentName(model, i) +
                   " is actuated but no tendon ends at it: expected at least one tendon"};
    for (int k = 0; k < 3; ++k) {
      const int qi = seg.q_index[static_cast<std::size_t>(k)];
      if (qi < 0) continue;
      const int pos = position[static_cast<std::size_t>(qi)];
      if (pos < 0)
        return Error{src + ": " + segmentName(model, i) +
                     ": coordinate not in actuated_indices: expected every coordinate of an "
                     "actuated segment to be actuated"};
      g.rows.push_back(pos);
      g.kinds.push_back(k);
    }
    const Index m = static_cast<Index>(g.rows.size());
    const Index n = static_cast<Index>(g.tendons.size());
    g.A.resize(m, n);
    g.fmin.resize(n);
    for (Index r = 0; r < m; ++r)
      for (Index c = 0; c < n; ++c)
        g.A(r, c) = a.jacobian_(g.rows[static_cast<std::size_t>(r)],
                                g.tendons[static_cast<std::size_t>(c)]);
    for (Index c = 0; c < n; ++c)
      g.fmin[c] = a.min_tension_[g.tendons[static_cast<std::size_t>(c)]];

    // Square layout: four tendons, all three coordinates, equal radius and pretension, 90° apart.
    bool square = n == 4 && m == 3 && g.kinds[0] == 0 && g.kinds[1] == 1 && g.kinds[2] == 2;
    if (square) {
      const double tol = options.layout_tolerance;
      std::array<double, 4> radius{};
      std::array<double, 4> angle{};
      for (std::size_t c = 0; c < 4; ++c) {
        const auto& d = tendons[static_cast<std::size_t>(g.tendons[c])].offset;
        radius[c] = d.norm();
        angle[c] = std::atan2(d.y(), d.x());
      }
      const double r0 = radius[0];
      const double psi0 = std::remainder(angle[0], std::numbers::pi / 2);
      std::array<int, 4> count{};
      g.c.assign(4, 0.0);
      g.s.assign(4, 0.0);
      g.n.assign(4, 0.0);
      for (std::size_t c = 0; c < 4 && square; ++c) {
        square =
            r0 > 0.0 && std::abs(radius[c] - r0) <= tol * r0 &&
            std::abs(g.fmin[static_cast<Index>(c)] - g.fmin[0]) <= tol * std::max(1.0, g.fmin[0]);
        const double steps = (angle[c] - psi0) / (std::numbers::pi / 2);
        const double k_real = std::round(steps);
        square = square && std::abs(steps - k_real) * (std::numbers::pi / 2) <= tol;
        const int k = ((static_cast<int>(k_real) % 4) + 4) % 4;
        ++count[static_cast<std::size_t>(k)];
        const double ck[4] = {1.0, 0.0, -1.0, 0.0};
        const double sk[4] = {0.0, 1.0, 0.0, -1.0};
        g.c[c] = ck[k];
        g.s[c] = sk[k];
        g.n[c] = (k % 2 == 0) ? 1.0 : -1.0;
      }
      square = square && count[0] == 1 && count[1] == 1 && count[2] == 1 && count[3] == 1;
      if (square) {
        g.radius = 0.25 * (radius[0] + radius[1] + radius[2] + radius[3]);
        g.cos0 = std::cos(psi0);
        g.sin0 = std::sin(psi0);
        g.min_tension = g.fmin[0];
        if (std::abs(std::abs(psi0) - std::numbers::pi / 4) <= tol) {
          g.layout = TendonLayout::kQuadrant;
        } else if (std::abs(psi0) <= tol) {
          g.layout = TendonLayout::kCardinal;
        } else {
          g.layout = TendonLayout::kSquare;
        }
      }
    }
    if (!square) {
      g.layout = TendonLayout::kGeneral;
      Eigen::JacobiSVD<MatrixX> svd(g.A, Eigen::ComputeFullU | Eigen::ComputeFullV);
      svd.setThreshold(1e-10);
      const Index rank = svd.rank();
      if (rank == 0)
        return Error{src + ": " + segmentName(model, i) +
                     ": tendon Jacobian block is zero: expected tendons that act on it"};
      const auto& sv = svd.singularValues();
      g.pinv = svd.matrixV().leftCols(rank) * sv.head(rank).cwiseInverse().asDiagonal() *
               svd.matrixU().leftCols(rank).transpose();
      const Index k = n - rank;
      g.null_basis = svd.matrixV().rightCols(k);
      g.E.resize(k + 1, n);
      g.E.topRows(k) = g.null_basis.transpose();
      g.row_weight.resize(m);
      for (Index r = 0; r < m; ++r) {
        const double norm = g.A.row(r).norm();
        const double base = norm > 0.0 ? 1.0 / norm : 1.0;
        g.row_weight[r] =
            g.kinds[static_cast<std::size_t>(r)] == 2 ? base : options.bending_priority * base;
      }
      g.A_weighted = g.row_weight.asDiagonal() * g.A;
      g.nnls = NnlsSolver(static_cast<int>(std::max(k + 1, m)), static_cast<int>(n));
      g.f = VectorX::Zero(k + 1);
      g.f[k] = 1.0;
      g.u.resize(n);
      g.x.resize(n);
      g.b.resize(m);
    }
    g.tau.resize(m);
    g.fp.resize(n);
    a.groups_.push_back(std::move(g));
  }
  return a;
}

TendonLayout TendonAllocator::layout(int group) const noexcept {
  SOFTSHAPE_DEMAND(group >= 0 && group < numGroups());
  return groups_[static_cast<std::size_t>(group)].layout;
}

int TendonAllocator::groupSegment(int group) const noexcept {
  SOFTSHAPE_DEMAND(group >= 0 && group < numGroups());
  return groups_[static_cast<std::size_t>(group)].segment;
}

void TendonAllocator::allocateSquare(const Group& g,
                                     const ConstVectorRef& tau,
                                     VectorRef F,
                                     AllocationReport& r) noexcept {
  const double tx = tau[g.rows[0]];
  const double ty = tau[g.rows[1]];
  double tl = tau[g.rows[2]];
  // Bending demand in the layout frame (rotated by ψ0).
  const double txp = g.cos0 * tx + g.sin0 * ty;
  const double typ = -g.sin0 * tx + g.cos0 * ty;
  const double fmin = g.min_tension;
  const double tl_max = -(4.0 * fmin + (std::abs(txp) + std::abs(typ)) / g.radius);
  if (tl > tl_max) {
    r.max_saturation = std::max(r.max_saturation, tl - tl_max);
    if (g.segment < 32) r.saturated_segments |= (1u << static_cast<unsigned>(g.segment));
    r.status = worse(r.status, AllocationStatus::kSaturated);
    tl = tl_max;
  }
  double tp[4];
  double lo = -std::numeric_limits<double>::infinity();
  double hi = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < 4; ++c) {
    tp[c] = (g.c[c] * txp + g.s[c] * typ) / (2.0 * g.radius) - 0.25 * tl;
    if (g.n[c] > 0.0) {
      lo = std::max(lo, fmin - tp[c]);
    } else {
      hi = std::min(hi, tp[c] - fmin);
    }
  }
  // λ* = clamp(0, λ_lo, λ_hi); after saturation λ_lo ≤ λ_hi up to rounding.
  const double lambda = lo > hi ? 0.5 * (lo + hi) : std::clamp(0.0, lo, hi);
  for (std::size_t c = 0; c < 4; ++c) F[g.tendons[c]] = std::max(tp[c] + lambda * g.n[c], fmin);
}

void TendonAllocator::allocateGeneral(Group& g,
                                      const ConstVectorRef& tau,
                                      VectorRef F,
                                      AllocationReport& r) const noexcept {
  const Index m = g.A.rows();
  const Index n = g.A.cols();
  const Index k = g.null_basis.cols();
  for (Index row = 0; row < m; ++row) g.tau[row] = tau[g.rows[static_cast<std::size_t>(row)]];
  // Minimum-norm particular solution F_p = A⁺τ, then the least-distance problem on the null
  // space: min |z|² s.t. N z ≥ F_min − F_p (Lawson–Hanson §23.4, via NNLS).
  g.fp.noalias() = g.pinv * g.tau;
  g.E.row(k) = (g.fmin - g.fp).transpose();
  const int it = g.nnls.solve(g.E, g.f, g.u);
  r.qp_iterations += std::max(it, 0);
  bool feasible = it >= 0;
  double rk = 0.0;
  if (feasible) {
    // Residual r = E u − f; z = −r_{0..k−1}/r_k.
    rk = g.E.row(k).dot(g.u) - 1.0;
    const double scale = std::max(1.0, g.fmin.cwiseAbs().maxCoeff() + g.fp.cwiseAbs().maxCoeff());
    feasible = rk < -1e-12;
    if (feasible) {
      for (Index j = 0; j < n; ++j) {
        double v = g.fp[j];
        for (Index c = 0; c < k; ++c) v += g.null_basis(j, c) * (-(g.E.row(c).dot(g.u)) / rk);
        g.x[j] = v;
      }
      for (Index j = 0; j < n; ++j) feasible = feasible && g.x[j] >= g.fmin[j] - 1e-9 * scale;
    }
  }
  if (feasible) {
    for (Index j = 0; j < n; ++j)
      F[g.tendons[static_cast<std::size_t>(j)]] = std::max(g.x[j], g.fmin[j]);
    return;
  }
  // Infeasible: weighted least squares over F = F_min + x, x ≥ 0 (bending rows first).
  for (Index row = 0; row < m; ++row)
    g.b[row] = g.row_weight[row] * (g.tau[row] - g.A.row(row).dot(g.fmin));
  const int it2 = g.nnls.solve(g.A_weighted, g.b, g.x);
  r.qp_iterations += std::max(it2, 0);
  for (Index j = 0; j < n; ++j)
    F[g.tendons[static_cast<std::size_t>(j)]] = g.fmin[j] + std::max(g.x[j], 0.0);
  if (g.segment < 32) r.infeasible_segments |= (1u << static_cast<unsigned>(g.segment));
  r.status = worse(r.status, AllocationStatus::kInfeasible);
}

AllocationStatus TendonAllocator::allocate(const ConstVectorRef& tau_actuated,
                                           VectorRef tensions,
                                           AllocationReport& report) noexcept {
  SOFTSHAPE_DEMAND(tau_actuated.size() == num_actuated_);
  SOFTSHAPE_DEMAND(tensions.size() == num_tendons_);
  report = AllocationReport{};
  tensions = min_tension_;
  if (!tau_actuated.allFinite()) {
    report.status = AllocationStatus::kInvalidInput;
    report.residual = std::numeric_limits<double>::infinity();
    return report.status;
  }
  for (Group& g : groups_) {
    if (g.layout == TendonLayout::kGeneral) {
      allocateGeneral(g, tau_actuated, tensions, report);
    } else {
      allocateSquare(g, tau_actuated, tensions, report);
    }
    for (Index row = 0; row < g.A.rows(); ++row) {
      double v = -tau_actuated[g.rows[static_cast<std::size_t>(row)]];
      for (Index c = 0; c < g.A.cols(); ++c)
        v += g.A(row, c) * tensions[g.tendons[static_cast<std::size_t>(c)]];
      report.residual = std::max(report.residual, std::abs(v));
    }
  }
  return report.status;
}

}  // namespace softshape
