#include "softshape/ident/identification.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <ceres/ceres.h>
#include <cmath>
#include <fmt/format.h>
#include <memory>

#include "softshape/dynamics/dynamics.hpp"
#include "softshape/model/data.hpp"
#include "softshape/runlog/columns.hpp"
#include "softshape/runlog/log.hpp"

namespace softshape::ident {
namespace {

/// Residual r = (b − Φ p) of one block of rows, linear in the parameter block p.
class LinearRows final : public ceres::CostFunction {
 public:
  LinearRows(MatrixX phi, VectorX b) : phi_(std::move(phi)), b_(std::move(b)) {
    set_num_residuals(static_cast<int>(b_.size()));
    mutable_parameter_block_sizes()->push_back(static_cast<int>(phi_.cols()));
  }
  bool Evaluate(double const* const* parameters,
                double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const VectorX> p(parameters[0], phi_.cols());
    Eigen::Map<VectorX> r(residuals, b_.size());
    r = b_ - phi_ * p;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> j(
          jacobians[0], phi_.rows(), phi_.cols());
      j = -phi_;
    }
    return true;
  }

 private:
  MatrixX phi_;
  VectorX b_;
};

struct LinearFit {
  VectorX p;
  VectorX standard_error;
  int rank{0};
  double rms{0.0};
  double condition{0.0};  ///< σ_max / σ_min of the weighted regressor (inf when singular)
};

/// Standard errors and rank of the linear model Φ p ≈ b at p.
void fitStatistics(const MatrixX& phi, const VectorX& b, double rank_tol, LinearFit& fit) {
  Eigen::ColPivHouseholderQR<MatrixX> qr(phi);
  qr.setThreshold(rank_tol);
  fit.rank = static_cast<int>(qr.rank());
  const Index m = phi.rows();
  const Index n = phi.cols();
  const VectorX r = b - phi * fit.p;
  const double rss = r.squaredNorm();
  fit.rms = m > 0 ? std::sqrt(rss / static_cast<double>(m)) : 0.0;
  fit.standard_error = VectorX::Constant(n, std::numeric_limits<double>::infinity());
  const Eigen::JacobiSVD<MatrixX> svd(phi);
  const VectorX& sv = svd.singularValues();
  fit.condition = sv.size() > 0 && sv[sv.size() - 1] > 0.0
                      ? sv[0] / sv[sv.size() - 1]
                      : std::numeric_limits<double>::infinity();
  if (fit.rank == n && m > n) {
    const double sigma2 = rss / static_cast<double>(m - n);
    const MatrixX cov = (phi.transpose() * phi).inverse() * sigma2;
    fit.standard_error = cov.diagonal().cwiseMax(0.0).cwiseSqrt();
  }
}

MatrixX smooth(const MatrixX& x, int window) {
  if (window <= 1) return x;
  const Index half = window / 2;
  MatrixX y(x.rows(), x.cols());
  for (Index i = 0; i < x.rows(); ++i) {
    const Index a = std::max<Index>(0, i - half);
    const Index e = std::min<Index>(x.rows() - 1, i + half);
    y.row(i) = x.middleRows(a, e - a + 1).colwise().mean();
  }
  return y;
}

std::string coordinateUnit(const Model& model, int k, bool damping) {
  const bool elong = !model.isAngle(k);
  if (damping) return elong ? "N*s/m" : "N*m*s/rad";
  return elong ? "N/m" : "N*m/rad";
}

}  // namespace

Expected<IdentificationData> dataFromLog(const Model& model,
                                         const runlog::Table& log,
                                         std::string_view actuation_path) {
  const int nq = model.nq;
  const int nt = static_cast<int>(model.tendon_jacobian.cols());
  const int tc = log.column("t");
  if (tc < 0) return Error{"log: no column 't'"};
  // Standard names (q_S1_dx, qd_S1_dx, tau_S1_dx, F_<tendon>) or the old simulator's (S1.dx,
  // d_S1.dx, tau_S1.dx, F1…).
  const auto coords = runlog::coordinateIds(model);
  const bool standard = nq > 0 && log.column("q_" + coords[0]) >= 0;
  std::vector<int> qc(static_cast<std::size_t>(nq)), vc(qc.size()), tauc(qc.size());
  std::vector<int> fc(static_cast<std::size_t>(nt), -1);
  if (standard) {
    auto layout = runlog::findColumns(log, model, runlog::kTime | runlog::kState, "log");
    if (!layout) return layout.error();
    qc = layout->q;
    vc = layout->qd;
    tauc = layout->tau;
    for (int j = 0; j < nt && static_cast<std::size_t>(j) < layout->f.size(); ++j)
      fc[static_cast<std::size_t>(j)] = layout->f[static_cast<std::size_t>(j)];
  } else {
    for (int k = 0; k < nq; ++k) {
      const std::string name = model.coordinateName(k);
      qc[static_cast<std::size_t>(k)] = log.column(name);
      vc[static_cast<std::size_t>(k)] = log.column("d_" + name);
      tauc[static_cast<std::size_t>(k)] = log.column("tau_" + name);
      if (qc[static_cast<std::size_t>(k)] < 0 || vc[static_cast<std::size_t>(k)] < 0)
        return Error{
            fmt::format("log: columns 'q_{}' and 'qd_{}' (or the old '{}' and 'd_{}') are "
                        "required (robot {})",
                        coords[static_cast<std::size_t>(k)],
                        coords[static_cast<std::size_t>(k)],
                        name,
                        name,
                        model.name)};
    }
    for (int j = 0; j < nt; ++j)
      fc[static_cast<std::size_t>(j)] = log.column("F" + std::to_string(j + 1));
  }
  // In a standard log of the stack path tau_ is the controller's command, realised through the
  // tensions F_: only J_T F counts. Otherwise (torque path, unknown, old logs whose tau_ column is
  // the plant's generalised-force input) τ = tau_ + J_T F.
  const bool use_tau = !standard || actuation_path != "stack";
  // Required force columns: the generalised force of every actuated coordinate (torque path), or
  // the tension of every tendon (stack path). A missing one would be read as zero force.
  if (use_tau) {
    for (const Index k : model.actuated_indices) {
      const auto ku = static_cast<std::size_t>(k);
      if (tauc[ku] < 0)
        return Error{fmt::format(
            "log: no column '{}' (the generalised force of actuated "
            "coordinate {} of robot {}; path {})",
            standard ? "tau_" + coords[ku] : "tau_" + model.coordinateName(static_cast<int>(k)),
            model.coordinateName(static_cast<int>(k)),
            model.name,
            actuation_path.empty() ? "unknown" : std::string(actuation_path))};
    }
  } else {
    const auto tendons = runlog::tendonIds(model);
    for (int j = 0; j < nt; ++j)
      if (fc[static_cast<std::size_t>(j)] < 0)
        return Error{
            fmt::format("log: no column 'F_{}' (the tension of tendon {} of robot {}; "
                        "path stack)",
                        tendons[static_cast<std::size_t>(j)],
                        model.tendons[static_cast<std::size_t>(j)].name,
                        model.name)};
  }
  const auto value = [&](int r, int c) {
    const double v = c >= 0 ? log.at(r, c) : 0.0;
    return std::isfinite(v) ? v : 0.0;  // nan: not available on this backend
  };
  IdentificationData d;
  const int n = log.rows;
  d.t.resize(static_cast<std::size_t>(n));
  d.q.resize(n, nq);
  d.qdot.resize(n, nq);
  d.tau.setZero(n, nq);
  VectorX force(nt);
  for (int r = 0; r < n; ++r) {
    d.t[static_cast<std::size_t>(r)] = log.at(r, tc);
    if (!std::isfinite(d.t[static_cast<std::size_t>(r)]) ||
        (r > 0 && !(d.t[static_cast<std::size_t>(r)] > d.t[static_cast<std::size_t>(r - 1)])))
      return Error{fmt::format("log: row {}: t = {} is not after the previous row",
                               r,
                               d.t[static_cast<std::size_t>(r)])};
    for (int k = 0; k < nq; ++k) {
      d.q(r, k) = log.at(r, qc[static_cast<std::size_t>(k)]);
      d.qdot(r, k) = log.at(r, vc[static_cast<std::size_t>(k)]);
      if (!std::isfinite(d.q(r, k)) || !std::isfinite(d.qdot(r, k)))
        return Error{fmt::format(
            "log: row {}: the state of coordinate {} is not finite", r, model.coordinateName(k))};
      if (use_tau) d.tau(r, k) = value(r, tauc[static_cast<std::size_t>(k)]);
    }
    for (int j = 0; j < nt; ++j) force[j] = value(r, fc[static_cast<std::size_t>(j)]);
    if (nt > 0) d.tau.row(r) += (model.tendon_jacobian * force).transpose();
  }
  return d;
}

Expected<IdentificationData> readLogCsv(const Model& model, const std::string& path) {
  auto file = runlog::readLog(path);
  if (!file) return file.error();
  return dataFromLogFile(model, *file);
}

Expected<IdentificationData> dataFromLogFile(const Model& model, const runlog::LogFile& file) {
  const std::string& path = file.path;
  const runlog::Table& log = file.table;
  if (log.rows < 3) return Error{"log file '" + path + "': expected at least 3 data rows"};
  const auto& meta = file.metadata;
  if (meta.is_object() && meta.contains("robot") && meta["robot"].is_string() &&
      meta["robot"].get<std::string>() != model.name)
    return Error{
        fmt::format("log file '{}': recorded on robot '{}' ({}), not on '{}': identify "
                    "with the robot the log was recorded on",
                    path,
                    meta["robot"].get<std::string>(),
                    runlog::sidecarPath(path),
                    model.name)};
  std::string actuation_path;
  if (meta.is_object() && meta.contains("path") && meta["path"].is_string())
    actuation_path = meta["path"].get<std::string>();
  auto d = dataFromLog(model, log, actuation_path);
  if (!d) return Error{"log file '" + path + "': " + d.error().message};
  return d;
}

Expected<IdentificationResult> identifyParameters(const Model& model,
                                                  const IdentificationData& data_in,
                                                  const IdentificationOptions& o) {
  const int nq = model.nq;
  const Index n = static_cast<Index>(data_in.t.size());
  if (data_in.q.rows() != n || data_in.qdot.rows() != n || data_in.tau.rows() != n ||
      data_in.q.cols() != nq || data_in.qdot.cols() != nq || data_in.tau.cols() != nq)
    return Error{fmt::format(
        "identification data: q, qdot, tau must be {} × {} (robot {})", n, nq, model.name)};
  if (n < 3) return Error{"identification data: at least 3 samples are required"};
  if (o.smoothing_window < 1 || o.smoothing_window % 2 == 0)
    return Error{
        fmt::format("smoothing_window {}: expected an odd number >= 1", o.smoothing_window)};
  const MatrixX q = smooth(data_in.q, o.smoothing_window);
  const MatrixX v = smooth(data_in.qdot, o.smoothing_window);
  const MatrixX tau = smooth(data_in.tau, o.smoothing_window);
  const bool per_segment = o.parametrization == Parametrization::kSegment;
  const int np = per_segment ? model.num_segments : nq;

  // Parameter index and regressor scale c_k of every coordinate (K_k = p_j c_k).
  std::vector<int> param_of(static_cast<std::size_t>(nq));
  VectorX scale(nq);
  for (int k = 0; k < nq; ++k) {
    const int seg = model.coordinate_segment[static_cast<std::size_t>(k)];
    if (per_segment) {
      param_of[static_cast<std::size_t>(k)] = seg;
      const double e_nominal = model.segments[static_cast<std::size_t>(seg)].youngs_modulus;
      scale[k] = model.stiffness[k] / e_nominal;
    } else {
      param_of[static_cast<std::size_t>(k)] = k;
      scale[k] = 1.0;
    }
  }
  auto paramName = [&](int j, bool damping) {
    if (per_segment)
      return model.segments[static_cast<std::size_t>(j)].name + (damping ? ".eta" : ".E");
    return std::string(damping ? "D[" : "K[") + model.coordinateName(j) + "]";
  };

  IdentificationResult result;
  Data data(model);

  // Stage 1: equilibrium rows over the steady samples.
  std::vector<Index> steady;
  for (Index i = 1; i + 1 < n; ++i) {
    const double h =
        data_in.t[static_cast<std::size_t>(i + 1)] - data_in.t[static_cast<std::size_t>(i)];
    bool is_steady = true;
    for (int k = 0; k < nq && is_steady; ++k) {
      const bool elongation = !model.isAngle(k);
      const double v_tol =
          elongation ? o.steady_elongation_velocity_tolerance : o.steady_velocity_tolerance;
      const double a_tol =
          elongation ? o.steady_elongation_acceleration_tolerance : o.steady_acceleration_tolerance;
      is_steady = std::abs(v(i, k)) < v_tol && std::abs(v(i + 1, k) - v(i, k)) / h < a_tol;
    }
    if (is_steady) steady.push_back(i);
  }
  result.steady_samples = static_cast<int>(steady.size());
  if (static_cast<int>(steady.size()) * nq <= np)
    return Error{
        fmt::format("stiffness: {} steady-state samples (|q̇| < {} rad/s and {} m/s, "
                    "|q̈| < {} rad/s² and {} m/s²): too few for {} parameters (a log whose "
                    "velocity is noisy, e.g. from the stack path or a rig, needs wider "
                    "tolerances: --steady-velocity, --steady-velocity-dl)",
                    steady.size(),
                    o.steady_velocity_tolerance,
                    o.steady_elongation_velocity_tolerance,
                    o.steady_acceleration_tolerance,
                    o.steady_elongation_acceleration_tolerance,
                    np)};
  // Passes: stiffness (with the damping force of the previous pass removed from the quasi-static
  // rows), then damping; pass 0 has no damping estimate.
  VectorX d_hat = VectorX::Zero(nq);
  for (int pass = 0;; ++pass) {
    const Index rows1 = static_cast<Index>(steady.size()) * nq;
    MatrixX phi1 = MatrixX::Zero(rows1, np);
    VectorX b1(rows1);
    for (std::size_t s = 0; s < steady.size(); ++s) {
      const Index i = steady[s];
      const VectorX qi = q.row(i).transpose();
      const VectorX ti = 0.5 * (tau.row(i - 1) + tau.row(i)).transpose();
      computeGravity(model, data, qi);
      for (int k = 0; k < nq; ++k) {
        const Index row = static_cast<Index>(s) * nq + k;
        const double w = per_segment ? 1.0 : 1.0 / model.stiffness[k];
        // (τ_k − G_k)/c_k = p q_k (weighted)
        phi1(row, param_of[static_cast<std::size_t>(k)]) = w * qi[k];
        b1[row] = w * (ti[k] - data.G[k] - d_hat[k] * v(i, k)) / scale[k];
      }
    }
    LinearFit fit1;
    Eigen::ColPivHouseholderQR<MatrixX> qr1(phi1);
    qr1.setThreshold(o.rank_tolerance);
    if (qr1.rank() < np) {
      for (int j = 0; j < np; ++j)
        if (phi1.col(j).norm() <= o.rank_tolerance * phi1.norm())
          return Error{"stiffness: parameter " + paramName(j, false) +
                       " is not excited (its coordinates stay at 0 in every steady state)"};
      return Error{fmt::format("stiffness: regressor rank {} < {} parameters", qr1.rank(), np)};
    }
    fit1.p = qr1.solve(b1);
    fitStatistics(phi1, b1, o.rank_tolerance, fit1);
    if (!(fit1.condition <= kMaxCondition))
      return Error{fmt::format(
          "stiffness: the regressor's condition number {:.3g} exceeds {:.0e}: the log does not "
          "separate the parameters (excite every coordinate, or identify per segment)",
          fit1.condition,
          kMaxCondition)};
    result.stiffness_rank = fit1.rank;
    result.stiffness_rms = fit1.rms;
    result.stiffness_diagonal.resize(nq);
    for (int k = 0; k < nq; ++k)
      result.stiffness_diagonal[k] = fit1.p[param_of[static_cast<std::size_t>(k)]] * scale[k];
    for (int j = 0; j < np; ++j) {
      result.stiffness.push_back({paramName(j, false),
                                  per_segment ? "Pa" : coordinateUnit(model, j, false),
                                  fit1.p[j],
                                  fit1.standard_error[j]});
    }
    const VectorX& K = result.stiffness_diagonal;
    for (int k = 0; k < nq; ++k)
      if (!(K[k] > 0.0))
        return Error{
            fmt::format("stiffness: identified K[{}] = {}: expected > 0 (check the log's "
                        "steady states)",
                        model.coordinateName(k),
                        K[k])};

    // Stage 2: interval-averaged equation of motion.
    const Index rows2 = (n - 1) * nq;
    MatrixX phi2 = MatrixX::Zero(rows2, np);
    VectorX b2(rows2);
    const VectorX zero = VectorX::Zero(nq);
    for (Index i = 0; i + 1 < n; ++i) {
      const double h =
          data_in.t[static_cast<std::size_t>(i + 1)] - data_in.t[static_cast<std::size_t>(i)];
      const VectorX qm = 0.5 * (q.row(i) + q.row(i + 1)).transpose();
      const VectorX vm = (q.row(i + 1) - q.row(i)).transpose() / h;
      const VectorX am = (v.row(i + 1) - v.row(i)).transpose() / h;
      computeDynamicsTerms(model, data, qm, vm);
      const VectorX known = data.M * am + data.Cv + data.G + K.cwiseProduct(qm);
      for (int k = 0; k < nq; ++k) {
        const Index row = i * nq + k;
        const double w = 1.0 / K[k];
        const double coeff = per_segment ? K[k] : 1.0;  // D_k = p K_k or p
        phi2(row, param_of[static_cast<std::size_t>(k)]) = w * coeff * vm[k];
        b2[row] = w * (tau(i, k) - known[k]);
      }
    }
    result.dynamic_samples = static_cast<int>(n - 1);
    Eigen::ColPivHouseholderQR<MatrixX> qr2(phi2);
    qr2.setThreshold(o.rank_tolerance);
    if (qr2.rank() < np) {
      for (int j = 0; j < np; ++j)
        if (phi2.col(j).norm() <= o.rank_tolerance * phi2.norm())
          return Error{"damping: parameter " + paramName(j, true) +
                       " is not excited (its coordinates never move)"};
      return Error{fmt::format("damping: regressor rank {} < {} parameters", qr2.rank(), np)};
    }
    // Ceres, bounded below by 0, started from the unconstrained solution clipped to ≥ 0.
    VectorX p2 = qr2.solve(b2).cwiseMax(0.0);
    {
      ceres::Problem problem;
      const Index block = 50 * nq;  // rows per residual block
      for (Index start = 0; start < rows2; start += block) {
        const Index len = std::min(block, rows2 - start);
        problem.AddResidualBlock(
            new LinearRows(phi2.middleRows(start, len), b2.segment(start, len)),
            nullptr,
            p2.data());
      }
      for (int j = 0; j < np; ++j) problem.SetParameterLowerBound(p2.data(), j, 0.0);
      ceres::Solver::Options so;
      so.linear_solver_type = ceres::DENSE_QR;
      so.max_num_iterations = 50;
      so.function_tolerance = 1e-14;
      so.gradient_tolerance = 1e-16;
      so.parameter_tolerance = 1e-14;
      so.logging_type = ceres::SILENT;
      ceres::Solver::Summary summary;
      ceres::Solve(so, &problem, &summary);
      if (!summary.IsSolutionUsable()) return Error{"damping: Ceres failed: " + summary.message};
    }
    LinearFit fit2;
    fit2.p = p2;
    fitStatistics(phi2, b2, o.rank_tolerance, fit2);
    if (!(fit2.condition <= kMaxCondition))
      return Error{fmt::format(
          "damping: the regressor's condition number {:.3g} exceeds {:.0e}: the log does not "
          "separate the parameters (excite every coordinate, or identify per segment)",
          fit2.condition,
          kMaxCondition)};
    result.damping_rank = fit2.rank;
    result.damping_rms = fit2.rms;
    result.damping_diagonal.resize(nq);
    for (int k = 0; k < nq; ++k) {
      const double p = p2[param_of[static_cast<std::size_t>(k)]];
      result.damping_diagonal[k] = per_segment ? p * K[k] : p;
    }
    for (int j = 0; j < np; ++j)
      result.damping.push_back({paramName(j, true),
                                per_segment ? "s" : coordinateUnit(model, j, true),
                                p2[j],
                                fit2.standard_error[j]});
    if (pass >= o.refinement_passes) {
      result.stiffness_condition = fit1.condition;
      result.damping_condition = fit2.condition;
      break;
    }
    d_hat = result.damping_diagonal;
    result.stiffness.clear();
    result.damping.clear();
  }
  // Identifiability: a value without a finite standard error is not a result.
  const auto check =
      [&](const std::vector<IdentifiedParameter>& params, const char* stage, int rows) -> Status {
    for (const auto& p : params)
      if (!std::isfinite(p.value) || !std::isfinite(p.standard_error))
        return Error{fmt::format(
            "{}: {} = {:.6g} has no finite standard error ({} rows for {} parameters): the log "
            "does not determine it; record more samples",
            stage,
            p.name,
            p.value,
            rows,
            params.size())};
    return {};
  };
  if (auto s = check(result.stiffness, "stiffness", result.steady_samples * nq); !s)
    return Error{s.message()};
  if (auto s = check(result.damping, "damping", result.dynamic_samples * nq); !s)
    return Error{s.message()};
  return result;
}

}  // namespace softshape::ident
