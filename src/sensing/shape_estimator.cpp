#include "softshape/sensing/shape_estimator.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace softshape {

SensorMeasurement::SensorMeasurement(const Model& model)
    : imu_quaternions(Matrix4X::Zero(4, static_cast<Index>(model.imus.size()))),
      imu_time(VectorX::Zero(static_cast<Index>(model.imus.size()))),
      motor_angles(VectorX::Zero(static_cast<Index>(model.motors.size()))) {
  imu_quaternions.row(0).setOnes();
}

Expected<ShapeEstimator> ShapeEstimator::create(const Model& model,
                                                const EstimatorOptions& options) {
  return build(model, options);
}

ShapeEstimator::ShapeEstimator(const Model& model, const EstimatorOptions& options)
    : ShapeEstimator(build(model, options).value()) {}

Expected<ShapeEstimator> ShapeEstimator::build(const Model& model,
                                               const EstimatorOptions& options) {
  auto positive = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!positive(options.max_imu_age) || !positive(options.quaternion_tolerance) ||
      !positive(options.max_twist) || !positive(options.max_encoder_mismatch))
    return Error{
        "estimator options: max_imu_age, quaternion_tolerance, max_twist and "
        "max_encoder_mismatch: expected finite and > 0"};
  auto imu = ImuMap::create(model);
  if (!imu) return imu.error();
  auto enc = TendonEncoderMap::create(model);
  if (!enc) return enc.error();
  auto vel = VelocityFilter::create(
      model.nq, options.velocity_cutoff_hz, options.sample_period, options.velocity_filter);
  if (!vel) return vel.error();
  ShapeEstimator e;
  e.options_ = options;
  e.nq_ = model.nq;
  e.imu_map_ = std::move(*imu);
  e.encoders_ = std::move(*enc);
  e.velocity_ = std::move(*vel);
  for (int i = 0; i < model.num_segments; ++i) {
    const SegmentModel& s = model.segments[static_cast<std::size_t>(i)];
    if (s.q_index[2] >= 0 && !e.encoders_.segmentMeasured(i))
      return Error{(model.source.empty() ? std::string("robot") : model.source) + ": segments[" +
                   std::to_string(i) + "] '" + s.name +
                   "': elongation dL is a coordinate but no tendon measures it: expected tendons "
                   "ending at the segment or frozen: [dL]"};
    e.q_index_.push_back(s.q_index);
  }
  const auto ns = static_cast<std::size_t>(model.num_segments);
  e.diagnostics_.bending.assign(ns, SegmentBending{});
  e.diagnostics_.tendon_estimate.assign(ns, Vector3::Zero());
  e.diagnostics_.tendon_lengths = VectorX::Zero(e.encoders_.numTendons());
  e.imu_rotation_.assign(static_cast<std::size_t>(e.imu_map_.numImus()), Matrix3::Identity());
  e.segment_rotation_.assign(ns, Matrix3::Identity());
  e.held_q_ = VectorX::Zero(model.nq);
  return e;
}

void ShapeEstimator::reset() noexcept {
  velocity_.reset();
  has_time_ = false;
  held_q_.setZero();
  for (Matrix3& R : imu_rotation_) R.setIdentity();
}

EstimatorStatus ShapeEstimator::update(const SensorMeasurement& m,
                                       VectorRef q,
                                       VectorRef qdot) noexcept {
  SOFTSHAPE_DEMAND(q.size() == nq_ && qdot.size() == nq_);
  SOFTSHAPE_DEMAND(m.imu_quaternions.cols() == imu_map_.numImus());
  SOFTSHAPE_DEMAND(m.imu_time.size() == imu_map_.numImus());
  SOFTSHAPE_DEMAND(m.motor_angles.size() == encoders_.numMotors());
  EstimatorDiagnostics& d = diagnostics_;
  std::uint32_t flags = 0;
  const bool time_ok = std::isfinite(m.time) && (!has_time_ || m.time > last_time_);
  if (!time_ok) flags |= kFlagInvalidTime;

  for (int k = 0; k < imu_map_.numImus(); ++k) {
    const auto ku = static_cast<std::size_t>(k);
    const QuaternionStatus s = quaternionToRotation(
        m.imu_quaternions.col(k), imu_rotation_[ku], options_.quaternion_tolerance);
    if (s == QuaternionStatus::kInvalid) flags |= kFlagInvalidQuaternion;
    if (s == QuaternionStatus::kNotUnit) flags |= kFlagNonUnitQuaternion;
    if (!(m.time - m.imu_time[k] <= options_.max_imu_age)) flags |= kFlagStaleImu;
  }
  imu_map_.segmentRotations(imu_rotation_, segment_rotation_);

  q = held_q_;
  d.max_twist = 0.0;
  d.max_encoder_mismatch = 0.0;
  const bool encoders_ok = m.motor_angles.allFinite();
  if (!encoders_ok) flags |= kFlagInvalidEncoder;
  if (encoders_ok) encoders_.tendonLengths(m.motor_angles, d.tendon_lengths);
  for (std::size_t i = 0; i < q_index_.size(); ++i) {
    const auto& idx = q_index_[i];
    const int seg = static_cast<int>(i);
    const bool has_imu = imu_map_.imuOfSegment(seg) >= 0;
    if (has_imu) {
      const SegmentBending b = bendingFromRotation(segment_rotation_[i]);
      d.bending[i] = b;
      d.max_twist = std::max(d.max_twist, std::abs(b.twist));
      if (idx[0] >= 0) q[idx[0]] = b.dx;
      if (idx[1] >= 0) q[idx[1]] = b.dy;
    }
    if (encoders_ok && encoders_.segmentMeasured(seg)) {
      const Vector3 est = encoders_.segmentFromLengths(seg, d.tendon_lengths);
      d.tendon_estimate[i] = est;
      if (idx[2] >= 0) q[idx[2]] = est.z();
      if (has_imu) {
        d.max_encoder_mismatch = std::max({d.max_encoder_mismatch,
                                           std::abs(est.x() - d.bending[i].dx),
                                           std::abs(est.y() - d.bending[i].dy)});
      }
    }
  }
  if (d.max_twist > options_.max_twist) flags |= kFlagLargeTwist;
  if (d.max_encoder_mismatch > options_.max_encoder_mismatch) flags |= kFlagEncoderMismatch;
  held_q_ = q;

  if (time_ok) {
    const double dt = has_time_ ? m.time - last_time_ : 0.0;
    (void)velocity_.update(q, dt, qdot);
    last_time_ = m.time;
    has_time_ = true;
  } else {
    (void)velocity_.update(q, -1.0, qdot);  // holds the previous estimate
  }
  d.flags = flags;

  if (flags & kFlagInvalidTime) return EstimatorStatus::kInvalidTime;
  if (flags & kFlagInvalidEncoder) return EstimatorStatus::kInvalidEncoder;
  if (flags & kFlagInvalidQuaternion) return EstimatorStatus::kInvalidQuaternion;
  if (flags & kFlagStaleImu) return EstimatorStatus::kStaleImu;
  if (flags & kFlagNonUnitQuaternion) return EstimatorStatus::kNonUnitQuaternion;
  if (flags & kFlagEncoderMismatch) return EstimatorStatus::kEncoderMismatch;
  if (flags & kFlagLargeTwist) return EstimatorStatus::kLargeTwist;
  return EstimatorStatus::kOk;
}

}  // namespace softshape
