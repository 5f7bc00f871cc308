#pragma once
// IMU orientation → segment bending (frames and signs: docs/conventions.md).
//
// Frames and symbols, per IMU k fixed at the tip of segment i:
//   Q_k = R_world_k,imu     the fused orientation the IMU reports (its own world frame),
//   M_k = R_imu,tip         constant mount: tip-frame axes in IMU axes (the robot file stores its
//                           transpose, ImuSite::mount = R_tip_imu),
//   W_k = R_world_k,base    constant alignment of the robot base in IMU k's world frame.
// The tip pose in the robot base is P_i = W_kᵀ Q_k M_k, and segment i's own rotation is
//   R_i = T_iᵀ P_{i−1}ᵀ P_i     (P_{−1} = I, T_i = rotation of segment i's mount),
// which for one shared world frame and T = I is the thesis's R_01 = Wᵀ Q_1 M_1,
// R_12 = M_1ᵀ Q_1ᵀ Q_2 M_2. PCC makes R_i the rotation by Δ about (−sinφ, cosφ, 0), i.e.
// ω = log(R_i)^∨ = (−Δy, Δx, 0): Δx = ω_y, Δy = −ω_x, and ω_z (twist) is a model-mismatch
// diagnostic.

#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/model/model.hpp"

namespace softshape {

using Matrix4X = Eigen::Matrix<double, 4, Eigen::Dynamic>;

/// Outcome of a quaternion conversion.
enum class [[nodiscard]] QuaternionStatus{
    kOk,
    kNotUnit,  ///< | |q| − 1 | exceeded the tolerance; the normalised rotation was still returned
    kInvalid,  ///< not finite or |q| < 0.5: R left unchanged
};

/// Quaternion (w, x, y, z), normalised first → rotation matrix. noexcept, no allocation.
QuaternionStatus quaternionToRotation(const Eigen::Vector4d& wxyz,
                                      Matrix3& R,
                                      double unit_tolerance = 0.05) noexcept;

/// Bending of one segment from its relative rotation.
struct SegmentBending {
  double dx{0.0};     ///< Δx [rad]
  double dy{0.0};     ///< Δy [rad]
  double twist{0.0};  ///< rotation about the tip z axis [rad]; 0 for an exact PCC segment
};

/// (Δx, Δy, twist) by the SO(3) log map: ω = log(R)^∨, Δx = ω_y, Δy = −ω_x, twist = ω_z.
SegmentBending bendingFromRotation(const Matrix3& R) noexcept;
/// The cheaper closed form: Δ = atan2(√(R02² + R12²), R22), Δx = (R02 − R20)/(2β(Δ²)),
/// Δy = (R12 − R21)/(2β(Δ²)), twist ≈ (R10 − R01)/(2β(Δ²)). Equal to the log map for PCC rotations.
SegmentBending bendingFromRotationAtan2(const Matrix3& R) noexcept;

/// Mount and world alignment of every IMU (ordered as model.imus).
struct ImuCalibration {
  std::vector<Matrix3> world_base;  ///< W_k = R_world_k,base
  std::vector<Matrix3> imu_tip;     ///< M_k = R_imu,tip
};

/// Maps IMU quaternions to per-segment rotations and bending; built once from a Model.
class ImuMap {
 public:
  ImuMap() = default;  ///< empty; use create()
  /// Requires at most one IMU per segment and an IMU on every segment with a bending coordinate.
  [[nodiscard]] static Expected<ImuMap> create(const Model& model);
  explicit ImuMap(const Model& model);

  /// The nominal calibration from the model: W_k = base rotation, M_k = mountᵀ.
  [[nodiscard]] static ImuCalibration nominalCalibration(const Model& model);
  /// Replaces the calibration (sizes and orthonormality checked).
  Status setCalibration(const ImuCalibration& calibration);
  [[nodiscard]] const ImuCalibration& calibration() const noexcept { return calibration_; }

  [[nodiscard]] int numImus() const noexcept {
    return static_cast<int>(calibration_.imu_tip.size());
  }
  [[nodiscard]] int numSegments() const noexcept { return static_cast<int>(segment_imu_.size()); }
  /// IMU index at the tip of `segment`, −1 when none (its bending is frozen).
  [[nodiscard]] int imuOfSegment(int segment) const noexcept;
  /// Segment carrying IMU k.
  [[nodiscard]] int segmentOfImu(int imu) const noexcept;
  /// Rotation of segment i's mount T_i (previous tip → its base).
  [[nodiscard]] const Matrix3& mountRotation(int segment) const noexcept;

  /// Segment rotations R_i (numSegments()) from IMU orientations Q_k (numImus()). noexcept.
  void segmentRotations(const std::vector<Matrix3>& imu_orientations,
                        std::vector<Matrix3>& segment_rotations) const noexcept;

 private:
  static Expected<ImuMap> build(const Model& model);
  ImuCalibration calibration_;
  std::vector<int> segment_imu_;
  std::vector<int> imu_segment_;
  std::vector<Matrix3> mount_;
};

/// One bent calibration pose: the IMU quaternions and, for each IMU, the bending axis expected in
/// its segment-tip frame at the straight pose (unit; zero when that IMU does not rotate or the axis
/// is unknown). bendingAxesForDirection() gives the axes for a single bent segment.
struct BentCalibrationPose {
  Matrix4X quaternions;       ///< 4 × numImus, (w, x, y, z)
  std::vector<Vector3> axes;  ///< numImus
};

struct ImuCalibrationOptions {
  /// Assume each IMU's z axis lies along the backbone (M_k e_z = e_z): one bent pose then suffices.
  bool imu_z_along_backbone{false};
  /// Bent poses whose IMU rotation is smaller than this [rad] are ignored for that IMU.
  double min_bend_angle{0.05};
};

/// Expected bending axes (in each IMU's straight-pose tip frame) when only `segment` bends toward
/// direction ψ [rad] (from +x toward +y of its base frame; pulling a tendon at offset d bends
/// toward ψ = atan2(d_y, d_x)) and all other segments are straight. IMUs before the segment get
/// zero.
std::vector<Vector3> bendingAxesForDirection(const Model& model, int segment, double psi);

/// Calibration: from the straight pose (q = 0) and bent poses with known axes,
/// M_k by Wahba's problem (SVD) on the axis pairs a_imu = M_k a_tip, then W_k = Q_k⁰ M_k C_kᵀ with
/// C_k the product of the mount rotations up to IMU k. The Error names the IMU lacking information.
[[nodiscard]] Expected<ImuCalibration> calibrateImus(const Model& model,
                                                     const Matrix4X& straight_quaternions,
                                                     const std::vector<BentCalibrationPose>& bent,
                                                     const ImuCalibrationOptions& options = {});

}  // namespace softshape
