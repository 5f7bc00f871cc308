#pragma once
// Stiffness and damping identification from logged (t, q, q̇, τ) data (thesis §V-B: "least-squares
// ... first the stiffness from the equilibrium equation, then damping from the equation of
// motion").
//
// Stage 1, stiffness: over the steady-state samples (|q̇_k| and |Δq̇_k/h| below tolerances)
//   τ − G(q) = K q,
// linear least squares (column-pivoted QR) for either one Young's modulus E_i per segment
// (K_k = E_i c_k with c_k = I/L0 or A/L0, taken from the nominal model as K_k^nom / E_i^nom, so an
// explicit stiffness override is scaled too), or one K_k per coordinate. Rows of coordinate k are
// divided by c_k (resp. K_k^nom) so bending and elongation rows are commensurate.
// Stage 2, damping: with K from stage 1, over every hold interval [t_j, t_{j+1}] the equation of
// motion averaged over the interval (a box filter on q̈, exact for the linear terms under the
// zero-order hold τ_j):
//   M(q_m) Δq̇/h + C(q_m, v_m) v_m + G(q_m) + K q_m + D Δq/h = τ_j,
//   q_m = (q_j + q_{j+1})/2, v_m = Δq/h, h = t_{j+1} − t_j,
// solved for η_i per segment (D_k = η_i K_k) or D_k per coordinate by Ceres with bounds ≥ 0
// (rows divided by K_k); `refinement_passes` then alternate the two stages. An optional centred
// moving average (odd window) smooths q, q̇, τ first. Standard errors: sqrt(diag(σ² (ΦᵀΦ)⁻¹)), σ² =
// RSS/(m − p) on the weighted rows.

#include <string>
#include <string_view>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/model/model.hpp"
#include "softshape/runlog/log.hpp"
#include "softshape/runlog/table.hpp"

namespace softshape::ident {

/// Logged samples: row i at t[i]; tau row i is the generalised force held over [t_i, t_{i+1}].
struct IdentificationData {
  std::vector<double> t;  ///< [s], strictly increasing
  MatrixX q;              ///< samples × nq [rad, m]
  MatrixX qdot;           ///< samples × nq [rad/s, m/s]
  MatrixX tau;            ///< samples × nq [N·m, N]
};

/// From a run log (runlog::Table). Reads the standard columns (t, q_<c>, qd_<c>, tau_<c>,
/// F_<tendon>, docs/log-format.md) or the old simulator's (S1.dx, d_S1.dx, tau_S1.dx, F1…).
/// τ = tau_ + J_T F (NaN read as 0); in a standard log of the stack path (`actuation_path`
/// "stack", the metadata's "path") tau_ is the controller's command realised through the
/// tensions, so τ = J_T F only.
[[nodiscard]] Expected<IdentificationData> dataFromLog(const Model& model,
                                                       const runlog::Table& log,
                                                       std::string_view actuation_path = {});
/// Reads a log with runlog::readLog (either format; the sidecar's "path" selects the τ rule) and
/// converts it with dataFromLog. Errors name the file (and line:column for parse errors).
[[nodiscard]] Expected<IdentificationData> readLogCsv(const Model& model, const std::string& path);
/// The same from a log already read: refuses a log whose metadata names another robot than
/// `model`, and one without the force columns its path needs (tau_ of every actuated coordinate
/// on the torque path, F_ of every tendon on the stack path).
[[nodiscard]] Expected<IdentificationData> dataFromLogFile(const Model& model,
                                                           const runlog::LogFile& file);

enum class Parametrization {
  kSegment,   ///< E_i [Pa] and η_i [s] per segment
  kDiagonal,  ///< K_k and D_k per coordinate
};

struct IdentificationOptions {
  Parametrization parametrization{Parametrization::kSegment};
  /// Steady state: |q̇_k| and |Δq̇_k/h| below these for every coordinate. The residual damping
  /// force D q̇ of these samples is removed by the refinement passes.
  double steady_velocity_tolerance{1e-3};                 ///< angles [rad/s]
  double steady_acceleration_tolerance{1e-2};             ///< angles [rad/s²]
  double steady_elongation_velocity_tolerance{1e-4};      ///< δL [m/s]
  double steady_elongation_acceleration_tolerance{1e-3};  ///< δL [m/s²]
  int smoothing_window{1};                                ///< odd ≥ 1; 1 = no smoothing
  /// Extra passes that refit K with D̂ q̇ of the previous pass subtracted from the quasi-static
  /// rows (removes the bias of the steady samples' residual velocity), then D again.
  int refinement_passes{2};
  double rank_tolerance{1e-9};  ///< relative to the largest |R_ii| of the QR
};

struct IdentifiedParameter {
  std::string name;  ///< e.g. "S1.E", "S1.eta", "K[S1.dx]", "D[S1.dL]"
  std::string unit;  ///< "Pa", "s", "N*m/rad", "N/m", "N*m*s/rad", "N*s/m"
  double value{0.0};
  double standard_error{0.0};
};

struct IdentificationResult {
  std::vector<IdentifiedParameter> stiffness;
  std::vector<IdentifiedParameter> damping;
  VectorX stiffness_diagonal;  ///< identified K over q
  VectorX damping_diagonal;    ///< identified D over q
  int steady_samples{0};
  int dynamic_samples{0};
  int stiffness_rank{0};  ///< numerical rank of the stacked stiffness regressor
  int damping_rank{0};
  double stiffness_rms{0.0};  ///< RMS of the weighted residuals
  double damping_rms{0.0};
  double stiffness_condition{0.0};  ///< condition number of the weighted stiffness regressor
  double damping_condition{0.0};
};

/// Largest regressor condition number identifyParameters() accepts.
inline constexpr double kMaxCondition = 1e8;

/// Both stages. Fails (naming the parameter) when a regressor is rank-deficient, e.g. a segment
/// that never leaves q = 0 at rest or never moves, when too few samples qualify, when a
/// regressor's condition number exceeds kMaxCondition, or when a parameter has no finite standard
/// error.
[[nodiscard]] Expected<IdentificationResult> identifyParameters(
    const Model& model, const IdentificationData& data, const IdentificationOptions& options = {});

}  // namespace softshape::ident
