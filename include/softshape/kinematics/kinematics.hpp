#pragma once
// Forward kinematics of the PCC chain at any material point, backbone sampling and exact Jacobians
// (docs/conventions.md for frames and signs).

#include "softshape/core/types.hpp"
#include "softshape/kinematics/segment_local.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/model.hpp"

namespace softshape {

/// Local coordinates (Δx, Δy, δL) of `segment` taken from q (frozen ones are 0).
Vector3 segmentCoordinates(const SegmentModel& segment, const ConstVectorRef& q) noexcept;

/// Poses of every segment base and tip frame and the spatial Jacobian columns for q, with
/// frame velocities and column rates along v (pass v = 0 for poses only).
/// Writes data.segment_base, segment_tip, *_velocity, col_w, col_v, col_w_rate, col_v_rate.
void forwardKinematics(const Model& model,
                       Data& data,
                       const ConstVectorRef& q,
                       const ConstVectorRef& v);
/// Same with q̇ = 0 (allocates the zero q̇: in a per-tick path use the four-argument form).
void forwardKinematics(const Model& model, Data& data, const ConstVectorRef& q);

/// World pose of the backbone frame of `segment` at σ ∈ [0, 1] (after forwardKinematics with the
/// same q).
Isometry3 framePose(
    const Model& model, const Data& data, const ConstVectorRef& q, int segment, double sigma);

/// World-frame geometric Jacobian (6 × nq; rows 0–2 linear velocity of the backbone point, rows 3–5
/// angular velocity) of the frame of `segment` at σ, after forwardKinematics with the same q.
void frameJacobian(const Model& model,
                   const Data& data,
                   const ConstVectorRef& q,
                   int segment,
                   double sigma,
                   Eigen::Ref<Eigen::Matrix<double, 6, Eigen::Dynamic>> J);

/// Backbone points (3 × (N·points_per_segment + 1)), base to tip, after forwardKinematics.
Matrix3X sampleBackbone(const Model& model,
                        const Data& data,
                        const ConstVectorRef& q,
                        int points_per_segment);

namespace kinematics_detail {
/// Advances the base frame (R, o, ω, ȯ) of segment `i` to its tip, writes the spatial columns of
/// segment i's own coordinates into data, and returns the tip state in the same variables.
void propagateToTip(const SegmentModel& segment,
                    const kinematics::SegmentLocal& tip_local,
                    Data& data,
                    Matrix3& R,
                    Vector3& o,
                    Vector3& w,
                    Vector3& od) noexcept;
/// As propagateToTip, from RateJets of the whole tip rotation (C q̇ path): writes the spatial
/// columns but not their rates, and adds the own coordinates' Σ ċol q̇ to the spatial bias
/// acceleration (A_v, A_w) = Σ_b (ċol_v, ċol_w)_b q̇_b.
void propagateToTipBias(const SegmentModel& segment,
                        const kinematics::SegmentLocalRates& tip_local,
                        Data& data,
                        Matrix3& R,
                        Vector3& o,
                        Vector3& w,
                        Vector3& od,
                        Vector3& Av,
                        Vector3& Aw) noexcept;
/// Applies a rigid mount (tip → next base) to the frame state.
void applyMount(
    const Isometry3& mount, Matrix3& R, Vector3& o, const Vector3& w, Vector3& od) noexcept;
}  // namespace kinematics_detail

}  // namespace softshape
