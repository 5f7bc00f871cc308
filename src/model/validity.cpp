#include "softshape/model/validity.hpp"

#include <cmath>
#include <fmt/format.h>

#include "softshape/model/model.hpp"

namespace softshape {

StateCheck findStateFault(const Model& model,
                          const ConstVectorRef& q,
                          const ConstVectorRef& qdot) noexcept {
  StateCheck c;
  if (q.size() != model.nq || (qdot.size() != 0 && qdot.size() != model.nq)) {
    c.fault = StateFault::kNotFinite;
    return c;
  }
  for (int k = 0; k < model.nq; ++k) {
    const bool bad_q = !std::isfinite(q[k]);
    if (bad_q || (qdot.size() != 0 && !std::isfinite(qdot[k]))) {
      c.fault = StateFault::kNotFinite;
      c.coordinate = k;
      c.velocity = !bad_q;
      c.segment = model.coordinate_segment[static_cast<std::size_t>(k)];
      c.value = bad_q ? q[k] : qdot[k];
      return c;
    }
  }
  for (int i = 0; i < model.num_segments; ++i) {
    const SegmentModel& seg = model.segments[static_cast<std::size_t>(i)];
    const int ix = seg.q_index[0];
    const int iy = seg.q_index[1];
    const int il = seg.q_index[2];
    const double dx = ix >= 0 ? q[ix] : 0.0;
    const double dy = iy >= 0 ? q[iy] : 0.0;
    const double bending = std::hypot(dx, dy);
    if (bending > validity::kMaxBending) {
      c.fault = StateFault::kBending;
      c.coordinate = (ix >= 0 && (iy < 0 || std::abs(dx) >= std::abs(dy))) ? ix : iy;
      c.segment = i;
      c.value = q[c.coordinate];
      c.measure = bending;
      return c;
    }
    if (il < 0) continue;
    const double length = seg.rest_length + q[il];
    const bool too_short = !(length >= validity::kMinLengthRatio * seg.rest_length);
    if (too_short || length > validity::kMaxLengthRatio * seg.rest_length) {
      c.fault = too_short ? StateFault::kTooShort : StateFault::kTooLong;
      c.coordinate = il;
      c.segment = i;
      c.value = q[il];
      c.measure = length;
      return c;
    }
  }
  return c;
}

std::string describeStateFault(const Model& model, const StateCheck& check) {
  if (check.ok()) return {};
  if (check.coordinate < 0) return fmt::format("a state of the wrong size: expected {}", model.nq);
  const std::string name = model.coordinateName(check.coordinate);
  const bool angle = model.isAngle(check.coordinate);
  const char* unit = angle ? "rad" : "m";
  const SegmentModel& seg = model.segments[static_cast<std::size_t>(check.segment)];
  switch (check.fault) {
    case StateFault::kNotFinite:
      return check.velocity
                 ? fmt::format("velocity of {} = {}: expected a finite number [{}/s]",
                               name,
                               check.value,
                               unit)
                 : fmt::format("{} = {}: expected a finite number [{}]", name, check.value, unit);
    case StateFault::kBending:
      return fmt::format(
          "{} = {:.6g} rad: bending |Δ| = {:.6g} rad of segment {}: expected |Δ| <= 2π = {:.4f} "
          "rad (the model's validity domain, docs/model.md §8)",
          name,
          check.value,
          check.measure,
          seg.name,
          validity::kMaxBending);
    case StateFault::kTooShort:
    case StateFault::kTooLong:
      return fmt::format(
          "{} = {:.6g} m: length L0 + δL = {:.6g} m of segment {}: expected {:.6g}..{:.6g} m "
          "(L0/10..10 L0, the model's validity domain, docs/model.md §8)",
          name,
          check.value,
          check.measure,
          seg.name,
          validity::kMinLengthRatio * seg.rest_length,
          validity::kMaxLengthRatio * seg.rest_length);
    case StateFault::kNone:
      break;
  }
  return {};
}

std::string describeState(const Model& model, const ConstVectorRef& q) {
  std::string out = "(";
  for (int k = 0; k < q.size() && k < model.nq; ++k) {
    out += fmt::format("{}{} {:.6g}", k > 0 ? ", " : "", model.coordinateName(k), q[k]);
  }
  return out + ")";
}

Status checkState(const Model& model, const ConstVectorRef& q) {
  return checkState(model, q, VectorX());
}

Status checkState(const Model& model, const ConstVectorRef& q, const ConstVectorRef& qdot) {
  if (q.size() != model.nq)
    return Error{fmt::format("configuration of {} values: expected nq = {}", q.size(), model.nq)};
  if (qdot.size() != 0 && qdot.size() != model.nq)
    return Error{fmt::format("velocity of {} values: expected nq = {}", qdot.size(), model.nq)};
  const StateCheck c = findStateFault(model, q, qdot);
  if (c.ok()) return Status::ok();
  return Error{describeStateFault(model, c)};
}

}  // namespace softshape
