#include "softshape/sensing/encoders.hpp"

#include <Eigen/QR>
#include <cmath>
#include <string>

namespace softshape {

Expected<TendonEncoderMap> TendonEncoderMap::create(const Model& model) {
  return build(model);
}

TendonEncoderMap::TendonEncoderMap(const Model& model) : TendonEncoderMap(build(model).value()) {}

Expected<TendonEncoderMap> TendonEncoderMap::build(const Model& model) {
  const std::string src = model.source.empty() ? std::string("robot") : model.source;
  TendonEncoderMap e;
  const auto& motors = model.motors;
  const auto& tendons = model.tendons;
  e.num_motors_ = static_cast<int>(motors.size());
  for (std::size_t j = 0; j < tendons.size(); ++j) {
    const TendonModel& t = tendons[j];
    const std::string f = src + ": tendons[" + std::to_string(j) + "]";
    if (t.motor < 0 || t.motor >= e.num_motors_)
      return Error{f + ".motor: value " + std::to_string(t.motor) +
                   ": expected a motor index in 0.." + std::to_string(e.num_motors_ - 1)};
    const MotorModel& m = motors[static_cast<std::size_t>(t.motor)];
    if (!(std::isfinite(m.spool_radius) && m.spool_radius > 0.0))
      return Error{src + ": motors[" + std::to_string(t.motor) + "].spool_radius: value " +
                   std::to_string(m.spool_radius) + " m: expected > 0 m"};
    if (m.direction != 1 && m.direction != -1)
      return Error{src + ": motors[" + std::to_string(t.motor) + "].direction: value " +
                   std::to_string(m.direction) + ": expected +1 or -1"};
    if (t.segment < 0 || t.segment >= model.num_segments)
      return Error{f + ".segment: value " + std::to_string(t.segment) +
                   ": expected a segment index"};
    e.tendon_motor_.push_back(t.motor);
    e.tendon_segment_.push_back(t.segment);
    e.offset_.push_back(t.offset);
    e.spool_signed_.push_back(static_cast<double>(m.direction) * m.spool_radius);
  }
  e.zero_angle_ = VectorX::Zero(e.num_motors_);
  e.zero_length_.resize(static_cast<Index>(tendons.size()));
  for (const SegmentModel& s : model.segments) {
    e.q_index_.push_back(s.q_index);
    e.rest_length_.push_back(s.rest_length);
  }
  for (int i = 0; i < model.num_segments; ++i) {
    SegmentFit fit;
    fit.rest_length = model.segments[static_cast<std::size_t>(i)].rest_length;
    for (std::size_t j = 0; j < tendons.size(); ++j)
      if (tendons[j].segment == i) fit.tendons.push_back(static_cast<int>(j));
    if (!fit.tendons.empty()) {
      const Index n = static_cast<Index>(fit.tendons.size());
      MatrixX A(n, 3);
      for (Index r = 0; r < n; ++r) {
        const auto& d =
            tendons[static_cast<std::size_t>(fit.tendons[static_cast<std::size_t>(r)])].offset;
        A.row(r) << -d.x(), -d.y(), 1.0;
      }
      fit.pinv = A.completeOrthogonalDecomposition().pseudoInverse();
    }
    e.fits_.push_back(std::move(fit));
  }
  // Zero offsets for the straight pose with θ⁰ = 0 until calibrated.
  e.lengthsFromConfiguration(VectorX::Zero(model.nq), e.zero_length_);
  return e;
}

void TendonEncoderMap::lengthsFromConfiguration(const ConstVectorRef& q,
                                                VectorRef lengths) const noexcept {
  SOFTSHAPE_DEMAND(lengths.size() == numTendons());
  for (std::size_t j = 0; j < tendon_motor_.size(); ++j) {
    const auto seg = static_cast<std::size_t>(tendon_segment_[j]);
    const auto& idx = q_index_[seg];
    const double dx = idx[0] >= 0 ? q[idx[0]] : 0.0;
    const double dy = idx[1] >= 0 ? q[idx[1]] : 0.0;
    const double dl = idx[2] >= 0 ? q[idx[2]] : 0.0;
    lengths[static_cast<Index>(j)] =
        rest_length_[seg] + dl - (offset_[j].x() * dx + offset_[j].y() * dy);
  }
}

Status TendonEncoderMap::calibrate(const ConstVectorRef& motor_angles,
                                   const ConstVectorRef& q_ref) {
  if (motor_angles.size() != num_motors_ || !motor_angles.allFinite())
    return Error{"encoder calibration: " + std::to_string(motor_angles.size()) +
                 " motor angles: expected " + std::to_string(num_motors_) + " finite values [rad]"};
  const int nq = static_cast<int>(q_ref.size());
  for (const auto& idx : q_index_)
    for (int k : idx)
      if (k >= nq)
        return Error{"encoder calibration: q_ref has " + std::to_string(nq) +
                     " entries: expected the model's nq"};
  zero_angle_ = motor_angles;
  lengthsFromConfiguration(q_ref, zero_length_);
  return Status::ok();
}

Status TendonEncoderMap::calibrate(const ConstVectorRef& motor_angles) {
  int nq = 0;
  for (const auto& idx : q_index_)
    for (int k : idx) nq = std::max(nq, k + 1);
  return calibrate(motor_angles, VectorX::Zero(nq));
}

void TendonEncoderMap::tendonLengths(const ConstVectorRef& motor_angles,
                                     VectorRef lengths) const noexcept {
  SOFTSHAPE_DEMAND(motor_angles.size() == num_motors_ && lengths.size() == numTendons());
  for (std::size_t j = 0; j < tendon_motor_.size(); ++j) {
    const int m = tendon_motor_[j];
    lengths[static_cast<Index>(j)] =
        zero_length_[static_cast<Index>(j)] - spool_signed_[j] * (motor_angles[m] - zero_angle_[m]);
  }
}

void TendonEncoderMap::motorAnglesFromConfiguration(const ConstVectorRef& q,
                                                    VectorRef motor_angles) const noexcept {
  SOFTSHAPE_DEMAND(motor_angles.size() == num_motors_);
  motor_angles = zero_angle_;
  for (std::size_t j = 0; j < tendon_motor_.size(); ++j) {
    const auto seg = static_cast<std::size_t>(tendon_segment_[j]);
    const auto& idx = q_index_[seg];
    const double dx = idx[0] >= 0 ? q[idx[0]] : 0.0;
    const double dy = idx[1] >= 0 ? q[idx[1]] : 0.0;
    const double dl = idx[2] >= 0 ? q[idx[2]] : 0.0;
    const double length = rest_length_[seg] + dl - (offset_[j].x() * dx + offset_[j].y() * dy);
    const int m = tendon_motor_[j];
    motor_angles[m] =
        zero_angle_[m] - (length - zero_length_[static_cast<Index>(j)]) / spool_signed_[j];
  }
}

bool TendonEncoderMap::segmentMeasured(int segment) const noexcept {
  SOFTSHAPE_DEMAND(segment >= 0 && segment < static_cast<int>(fits_.size()));
  return !fits_[static_cast<std::size_t>(segment)].tendons.empty();
}

Vector3 TendonEncoderMap::segmentFromLengths(int segment,
                                             const ConstVectorRef& lengths) const noexcept {
  SOFTSHAPE_DEMAND(segmentMeasured(segment));
  SOFTSHAPE_DEMAND(lengths.size() == numTendons());
  const SegmentFit& fit = fits_[static_cast<std::size_t>(segment)];
  Vector3 x = Vector3::Zero();
  for (std::size_t r = 0; r < fit.tendons.size(); ++r)
    x += fit.pinv.col(static_cast<Index>(r)) * (lengths[fit.tendons[r]] - fit.rest_length);
  return x;
}

}  // namespace softshape
