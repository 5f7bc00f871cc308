#include "softshape/sensing/imu.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <string>

#include "softshape/math/pcc_functions.hpp"
#include "softshape/math/so3.hpp"

namespace softshape {
namespace {

std::string sourceOf(const Model& model) {
  return model.source.empty() ? std::string("robot") : model.source;
}

bool isRotation(const Matrix3& R) {
  return R.allFinite() && (R.transpose() * R - Matrix3::Identity()).cwiseAbs().maxCoeff() < 1e-6 &&
         R.determinant() > 0.0;
}

}  // namespace

QuaternionStatus quaternionToRotation(const Eigen::Vector4d& wxyz,
                                      Matrix3& R,
                                      double unit_tolerance) noexcept {
  if (!wxyz.allFinite()) return QuaternionStatus::kInvalid;
  const double norm = wxyz.norm();
  if (!(norm >= 0.5)) return QuaternionStatus::kInvalid;
  const Quaternion q(wxyz[0] / norm, wxyz[1] / norm, wxyz[2] / norm, wxyz[3] / norm);
  R = q.toRotationMatrix();
  return std::abs(norm - 1.0) > unit_tolerance ? QuaternionStatus::kNotUnit : QuaternionStatus::kOk;
}

SegmentBending bendingFromRotation(const Matrix3& R) noexcept {
  const Vector3 w = math::logSO3(R);
  return SegmentBending{w.y(), -w.x(), w.z()};
}

SegmentBending bendingFromRotationAtan2(const Matrix3& R) noexcept {
  const double s = std::hypot(R(0, 2), R(1, 2));
  const double delta = std::atan2(s, R(2, 2));
  const double b = 2.0 * math::beta(delta * delta).value;
  return SegmentBending{(R(0, 2) - R(2, 0)) / b, (R(1, 2) - R(2, 1)) / b, (R(1, 0) - R(0, 1)) / b};
}

Expected<ImuMap> ImuMap::create(const Model& model) {
  return build(model);
}

ImuMap::ImuMap(const Model& model) : ImuMap(build(model).value()) {}

Expected<ImuMap> ImuMap::build(const Model& model) {
  const std::string src = sourceOf(model);
  ImuMap m;
  const auto& imus = model.imus;
  m.segment_imu_.assign(static_cast<std::size_t>(model.num_segments), -1);
  for (std::size_t k = 0; k < imus.size(); ++k) {
    const int seg = imus[k].segment;
    const std::string f = src + ": imus[" + std::to_string(k) + "] '" + imus[k].name + "'";
    if (seg < 0 || seg >= model.num_segments)
      return Error{f + ".segment: value " + std::to_string(seg) +
                   ": expected a segment index in 0.." + std::to_string(model.num_segments - 1)};
    if (m.segment_imu_[static_cast<std::size_t>(seg)] >= 0)
      return Error{f + ".segment: segment " + std::to_string(seg) + " already carries imus[" +
                   std::to_string(m.segment_imu_[static_cast<std::size_t>(seg)]) +
                   "]: expected one IMU per segment"};
    const double qn = imus[k].mount.coeffs().norm();
    if (!std::isfinite(qn) || qn < 0.5)
      return Error{f + ".mount: not a rotation quaternion (norm " + std::to_string(qn) + ")"};
    m.segment_imu_[static_cast<std::size_t>(seg)] = static_cast<int>(k);
    m.imu_segment_.push_back(seg);
  }
  for (int i = 0; i < model.num_segments; ++i) {
    const SegmentModel& s = model.segments[static_cast<std::size_t>(i)];
    const bool bends = s.q_index[0] >= 0 || s.q_index[1] >= 0;
    if (bends && m.segment_imu_[static_cast<std::size_t>(i)] < 0)
      return Error{src + ": segments[" + std::to_string(i) + "] '" + s.name +
                   "' has bending coordinates but no IMU at its tip: expected an entry in imus"};
    m.mount_.push_back(s.mount.linear());
  }
  m.calibration_ = nominalCalibration(model);
  return m;
}

ImuCalibration ImuMap::nominalCalibration(const Model& model) {
  ImuCalibration c;
  for (const ImuSite& imu : model.imus) {
    c.world_base.push_back(model.base.linear());
    c.imu_tip.push_back(imu.mount.normalized().toRotationMatrix().transpose());
  }
  return c;
}

Status ImuMap::setCalibration(const ImuCalibration& calibration) {
  if (calibration.world_base.size() != imu_segment_.size() ||
      calibration.imu_tip.size() != imu_segment_.size())
    return Error{"IMU calibration: " + std::to_string(calibration.world_base.size()) + " / " +
                 std::to_string(calibration.imu_tip.size()) + " rotations: expected " +
                 std::to_string(imu_segment_.size()) + " of each"};
  for (std::size_t k = 0; k < imu_segment_.size(); ++k) {
    if (!isRotation(calibration.world_base[k]) || !isRotation(calibration.imu_tip[k]))
      return Error{"IMU calibration: imu " + std::to_string(k) +
                   ": expected proper rotation matrices (orthonormal, det +1)"};
  }
  calibration_ = calibration;
  return Status::ok();
}

int ImuMap::imuOfSegment(int segment) const noexcept {
  SOFTSHAPE_DEMAND(segment >= 0 && segment < numSegments());
  return segment_imu_[static_cast<std::size_t>(segment)];
}

int ImuMap::segmentOfImu(int imu) const noexcept {
  SOFTSHAPE_DEMAND(imu >= 0 && imu < numImus());
  return imu_segment_[static_cast<std::size_t>(imu)];
}

const Matrix3& ImuMap::mountRotation(int segment) const noexcept {
  SOFTSHAPE_DEMAND(segment >= 0 && segment < numSegments());
  return mount_[static_cast<std::size_t>(segment)];
}

void ImuMap::segmentRotations(const std::vector<Matrix3>& imu_orientations,
                              std::vector<Matrix3>& segment_rotations) const noexcept {
  SOFTSHAPE_DEMAND(imu_orientations.size() == imu_segment_.size());
  SOFTSHAPE_DEMAND(segment_rotations.size() == segment_imu_.size());
  Matrix3 previous = Matrix3::Identity();  // P_{i−1}: previous tip in the robot base
  for (std::size_t i = 0; i < segment_imu_.size(); ++i) {
    const int k = segment_imu_[i];
    if (k < 0) {
      // Bending frozen: R_i = I, P_i = P_{i−1} T_i.
      segment_rotations[i].setIdentity();
      previous = previous * mount_[i];
      continue;
    }
    const auto ku = static_cast<std::size_t>(k);
    const Matrix3 P =
        calibration_.world_base[ku].transpose() * imu_orientations[ku] * calibration_.imu_tip[ku];
    segment_rotations[i].noalias() = (previous * mount_[i]).transpose() * P;
    previous = P;
  }
}

std::vector<Vector3> bendingAxesForDirection(const Model& model, int segment, double psi) {
  SOFTSHAPE_DEMAND(segment >= 0 && segment < model.num_segments);
  std::vector<Vector3> axes(model.imus.size(), Vector3::Zero());
  for (std::size_t k = 0; k < axes.size(); ++k) {
    const int j = model.imus[k].segment;
    if (j < segment) continue;
    // axis = (T_{i+1} … T_j)ᵀ n
    Matrix3 chain = Matrix3::Identity();
    for (int s = segment + 1; s <= j; ++s)
      chain = chain * model.segments[static_cast<std::size_t>(s)].mount.linear();
    axes[k] = chain.transpose() * Vector3(-std::sin(psi), std::cos(psi), 0.0);
  }
  return axes;
}

Expected<ImuCalibration> calibrateImus(const Model& model,
                                       const Matrix4X& straight_quaternions,
                                       const std::vector<BentCalibrationPose>& bent,
                                       const ImuCalibrationOptions& options) {
  auto map = ImuMap::create(model);
  if (!map) return map.error();
  const int n = map->numImus();
  if (straight_quaternions.cols() != n)
    return Error{"IMU calibration: straight pose has " +
                 std::to_string(straight_quaternions.cols()) + " quaternions: expected " +
                 std::to_string(n)};
  ImuCalibration c;
  for (int k = 0; k < n; ++k) {
    const std::string f = "IMU calibration: imus[" + std::to_string(k) + "]";
    Matrix3 Q0;
    if (quaternionToRotation(straight_quaternions.col(k), Q0) != QuaternionStatus::kOk)
      return Error{f + ": straight-pose quaternion not unit: expected |q| = 1"};
    // Wahba: B = Σ a_imu a_tipᵀ, M = U diag(1, 1, det(U V)) Vᵀ.
    Matrix3 B = Matrix3::Zero();
    int pairs = 0;
    for (std::size_t p = 0; p < bent.size(); ++p) {
      const BentCalibrationPose& pose = bent[p];
      if (pose.quaternions.cols() != n || static_cast<int>(pose.axes.size()) != n)
        return Error{"IMU calibration: bent pose " + std::to_string(p) + ": expected " +
                     std::to_string(n) + " quaternions and axes"};
      const Vector3 a_tip = pose.axes[static_cast<std::size_t>(k)];
      if (!(a_tip.norm() > 0.5)) continue;
      Matrix3 Q;
      if (quaternionToRotation(pose.quaternions.col(k), Q) != QuaternionStatus::kOk)
        return Error{f + ": bent pose " + std::to_string(p) + ": quaternion not unit"};
      const Vector3 w = math::logSO3(Q0.transpose() * Q);
      if (w.norm() < options.min_bend_angle) continue;
      B += (w / w.norm()) * a_tip.normalized().transpose();
      ++pairs;
    }
    if (options.imu_z_along_backbone) {
      B += Vector3::UnitZ() * Vector3::UnitZ().transpose();
      ++pairs;
    }
    Eigen::JacobiSVD<Matrix3> svd(B, Eigen::ComputeFullU | Eigen::ComputeFullV);
    if (pairs < 2 || svd.singularValues()[1] < 1e-3 * svd.singularValues()[0])
      return Error{f + ": the bent poses give " + std::to_string(pairs) +
                   " usable axis pairs, all parallel: expected two non-parallel bends (or "
                   "imu_z_along_backbone with one)"};
    Matrix3 D = Matrix3::Identity();
    D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
    const Matrix3 M = svd.matrixU() * D * svd.matrixV().transpose();
    // C_k: mount rotations from the base to IMU k's segment (straight chain).
    Matrix3 C = Matrix3::Identity();
    for (int s = 0; s <= map->segmentOfImu(k); ++s) C = C * map->mountRotation(s);
    c.world_base.push_back(Q0 * M * C.transpose());
    c.imu_tip.push_back(M);
  }
  return c;
}

}  // namespace softshape
