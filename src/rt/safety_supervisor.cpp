#include "softshape/rt/safety_supervisor.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <utility>

#include "softshape/core/assert.hpp"

namespace softshape::rt {

const char* toString(SafetyAction action) noexcept {
  switch (action) {
    case SafetyAction::kOk:
      return "ok";
    case SafetyAction::kClampCommands:
      return "clamp commands";
    case SafetyAction::kRampDown:
      return "ramp down";
    case SafetyAction::kTorqueOff:
      return "torque off";
  }
  return "unknown";
}

const char* toString(SafetyReason reason) noexcept {
  switch (reason) {
    case SafetyReason::kNone:
      return "none";
    case SafetyReason::kCurrentLimit:
      return "current limit";
    case SafetyReason::kTensionBelowMin:
      return "tension below minimum";
    case SafetyReason::kTensionAboveMax:
      return "tension above maximum";
    case SafetyReason::kWorkspace:
      return "outside workspace";
    case SafetyReason::kSensorStale:
      return "stale sensor";
    case SafetyReason::kSensorMissing:
      return "missing sensor";
    case SafetyReason::kBusErrors:
      return "consecutive bus errors";
    case SafetyReason::kNonFinite:
      return "non-finite input";
    case SafetyReason::kInputSize:
      return "input size mismatch";
  }
  return "unknown";
}

const char* toString(SafetyChannelGroup group) noexcept {
  switch (group) {
    case SafetyChannelGroup::kNone:
      return "none";
    case SafetyChannelGroup::kMotor:
      return "motor";
    case SafetyChannelGroup::kTendon:
      return "tendon";
    case SafetyChannelGroup::kCoordinate:
      return "coordinate";
    case SafetyChannelGroup::kSensor:
      return "sensor";
    case SafetyChannelGroup::kBus:
      return "bus";
  }
  return "unknown";
}

SafetyAction SafetyPolicy::actionFor(SafetyReason reason) const noexcept {
  switch (reason) {
    case SafetyReason::kNone:
      return SafetyAction::kOk;
    case SafetyReason::kCurrentLimit:
      return current_limit;
    case SafetyReason::kTensionBelowMin:
      return tension_below_min;
    case SafetyReason::kTensionAboveMax:
      return tension_above_max;
    case SafetyReason::kWorkspace:
      return workspace;
    case SafetyReason::kSensorStale:
      return sensor_stale;
    case SafetyReason::kSensorMissing:
      return sensor_missing;
    case SafetyReason::kBusErrors:
      return bus_errors;
    case SafetyReason::kNonFinite:
    case SafetyReason::kInputSize:
      return SafetyAction::kTorqueOff;
  }
  return SafetyAction::kTorqueOff;
}

namespace {

std::string num(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string field(const char* name, std::size_t i) {
  return std::string("SafetyConfig.") + name + "[" + std::to_string(i) + "]";
}

}  // namespace

Status validateSafetyConfig(const SafetyConfig& c) {
  for (std::size_t i = 0; i < c.max_abs_current.size(); ++i) {
    const double v = c.max_abs_current[i];
    if (!std::isfinite(v) || v <= 0.0) {
      return Error{field("max_abs_current", i) + " = " + num(v) + " [A] (expected finite, > 0)"};
    }
  }
  if (c.min_tension.size() != c.max_tension.size()) {
    return Error{"SafetyConfig.min_tension has " + std::to_string(c.min_tension.size()) +
                 " entries but max_tension has " + std::to_string(c.max_tension.size()) +
                 " (expected one pair per tendon)"};
  }
  for (std::size_t i = 0; i < c.min_tension.size(); ++i) {
    const double lo = c.min_tension[i];
    const double hi = c.max_tension[i];
    if (!std::isfinite(lo) || !std::isfinite(hi) || lo > hi) {
      return Error{field("min_tension", i) + " = " + num(lo) + " [N], " + field("max_tension", i) +
                   " = " + num(hi) + " [N] (expected finite with min <= max)"};
    }
  }
  for (std::size_t b = 0; b < c.workspace.size(); ++b) {
    const BoundBox& box = c.workspace[b];
    if (box.lower.size() != box.upper.size() || box.lower.empty() ||
        box.lower.size() != c.workspace.front().lower.size()) {
      return Error{"SafetyConfig.workspace[" + std::to_string(b) + "] has " +
                   std::to_string(box.lower.size()) + " lower and " +
                   std::to_string(box.upper.size()) +
                   " upper bounds (expected the same non-zero size in every box, " +
                   std::to_string(c.workspace.front().lower.size()) + ")"};
    }
    for (std::size_t j = 0; j < box.lower.size(); ++j) {
      if (std::isnan(box.lower[j]) || std::isnan(box.upper[j]) || box.lower[j] > box.upper[j]) {
        return Error{"SafetyConfig.workspace[" + std::to_string(b) + "] coordinate " +
                     std::to_string(j) + ": lower = " + num(box.lower[j]) +
                     ", upper = " + num(box.upper[j]) + " (expected lower <= upper, no NaN)"};
      }
    }
  }
  for (std::size_t i = 0; i < c.max_sensor_age.size(); ++i) {
    const double v = c.max_sensor_age[i];
    if (!std::isfinite(v) || v <= 0.0) {
      return Error{field("max_sensor_age", i) + " = " + num(v) + " [s] (expected finite, > 0)"};
    }
  }
  if (c.ramp_down_ticks < 1) {
    return Error{"SafetyConfig.ramp_down_ticks = 0 (expected >= 1)"};
  }
  return Status::ok();
}

std::string describe(const SafetyVerdict& v) {
  std::string out = std::string(toString(v.action)) + ": " + toString(v.reason);
  if (v.group != SafetyChannelGroup::kNone) {
    out += std::string(" (") + toString(v.group);
    if (v.channel != kNoChannel) out += " " + std::to_string(v.channel);
    out += ", value " + num(v.value) + ", limit " + num(v.limit) + ")";
  }
  if (v.latched) out += " [latched]";
  return out;
}

SafetySupervisor::SafetySupervisor(SafetyConfig config) : config_(std::move(config)) {
  const Status status = validateSafetyConfig(config_);
  if (!status) throw SetupError(status.message());
  coordinate_count_ = config_.workspace.empty() ? 0 : config_.workspace.front().lower.size();
  ramp_start_.assign(config_.max_abs_current.size(), 0.0);
}

namespace {

/// Keeps the most severe finding of the tick; on equal severity the first one found.
void consider(SafetyVerdict& worst,
              SafetyAction action,
              SafetyReason reason,
              SafetyChannelGroup group,
              std::size_t channel,
              double value,
              double limit) noexcept {
  if (action > worst.action) {
    worst.action = action;
    worst.reason = reason;
    worst.group = group;
    worst.channel = channel;
    worst.value = value;
    worst.limit = limit;
  }
}

}  // namespace

void SafetySupervisor::checkWorkspace(std::span<const double> q,
                                      SafetyVerdict& worst) const noexcept {
  for (std::size_t j = 0; j < q.size(); ++j) {
    if (!std::isfinite(q[j])) {
      consider(worst,
               SafetyAction::kTorqueOff,
               SafetyReason::kNonFinite,
               SafetyChannelGroup::kCoordinate,
               j,
               q[j],
               0.0);
      return;
    }
  }
  for (const BoundBox& box : config_.workspace) {
    bool inside = true;
    for (std::size_t j = 0; j < q.size() && inside; ++j) {
      inside = q[j] >= box.lower[j] && q[j] <= box.upper[j];
    }
    if (inside) return;
  }
  // Outside every box: name the first coordinate that leaves the first box.
  const BoundBox& box = config_.workspace.front();
  for (std::size_t j = 0; j < q.size(); ++j) {
    if (q[j] < box.lower[j] || q[j] > box.upper[j]) {
      consider(worst,
               config_.policy.workspace,
               SafetyReason::kWorkspace,
               SafetyChannelGroup::kCoordinate,
               j,
               q[j],
               q[j] < box.lower[j] ? box.lower[j] : box.upper[j]);
      return;
    }
  }
}

SafetyVerdict SafetySupervisor::check(const SafetyInputs& in) noexcept {
  SafetyVerdict worst;
  const auto sizeMismatch = [&](SafetyChannelGroup group, std::size_t got, std::size_t want) {
    if (got != want) {
      consider(worst,
               SafetyAction::kTorqueOff,
               SafetyReason::kInputSize,
               group,
               kNoChannel,
               static_cast<double>(got),
               static_cast<double>(want));
      return true;
    }
    return false;
  };
  const bool bad_size =
      sizeMismatch(SafetyChannelGroup::kMotor, in.motor_current.size(), motorCount()) ||
      sizeMismatch(SafetyChannelGroup::kTendon, in.tendon_tension.size(), tendonCount()) ||
      (coordinate_count_ > 0 &&
       sizeMismatch(SafetyChannelGroup::kCoordinate, in.q.size(), coordinate_count_)) ||
      sizeMismatch(SafetyChannelGroup::kSensor, in.sensor_age.size(), sensorCount());

  // The bus counter runs even with bad sizes, so that it stays in step with the ticks.
  bus_errors_in_row_ = in.bus_error ? bus_errors_in_row_ + 1 : 0;

  if (!bad_size) {
    const SafetyPolicy& policy = config_.policy;
    for (std::size_t i = 0; i < in.motor_current.size(); ++i) {
      const double v = in.motor_current[i];
      const double lim = config_.max_abs_current[i];
      if (!std::isfinite(v)) {
        consider(worst,
                 SafetyAction::kTorqueOff,
                 SafetyReason::kNonFinite,
                 SafetyChannelGroup::kMotor,
                 i,
                 v,
                 lim);
      } else if (std::abs(v) > lim) {
        consider(worst,
                 policy.current_limit,
                 SafetyReason::kCurrentLimit,
                 SafetyChannelGroup::kMotor,
                 i,
                 v,
                 lim);
      }
    }
    for (std::size_t i = 0; i < in.tendon_tension.size(); ++i) {
      const double v = in.tendon_tension[i];
      if (!std::isfinite(v)) {
        consider(worst,
                 SafetyAction::kTorqueOff,
                 SafetyReason::kNonFinite,
                 SafetyChannelGroup::kTendon,
                 i,
                 v,
                 0.0);
      } else if (v < config_.min_tension[i]) {
        consider(worst,
                 policy.tension_below_min,
                 SafetyReason::kTensionBelowMin,
                 SafetyChannelGroup::kTendon,
                 i,
                 v,
                 config_.min_tension[i]);
      } else if (v > config_.max_tension[i]) {
        consider(worst,
                 policy.tension_above_max,
                 SafetyReason::kTensionAboveMax,
                 SafetyChannelGroup::kTendon,
                 i,
                 v,
                 config_.max_tension[i]);
      }
    }
    if (coordinate_count_ > 0) checkWorkspace(in.q, worst);
    for (std::size_t i = 0; i < in.sensor_age.size(); ++i) {
      const double age = in.sensor_age[i];
      const double lim = config_.max_sensor_age[i];
      if (!std::isfinite(age)) {
        consider(worst,
                 policy.sensor_missing,
                 SafetyReason::kSensorMissing,
                 SafetyChannelGroup::kSensor,
                 i,
                 age,
                 lim);
      } else if (age > lim) {
        consider(worst,
                 policy.sensor_stale,
                 SafetyReason::kSensorStale,
                 SafetyChannelGroup::kSensor,
                 i,
                 age,
                 lim);
      }
    }
  }
  if (bus_errors_in_row_ > config_.max_consecutive_bus_errors) {
    consider(worst,
             config_.policy.bus_errors,
             SafetyReason::kBusErrors,
             SafetyChannelGroup::kBus,
             kNoChannel,
             static_cast<double>(bus_errors_in_row_),
             static_cast<double>(config_.max_consecutive_bus_errors));
  }

  // Latch (escalate only).
  if (worst.action >= SafetyAction::kRampDown && worst.action > latched_.action) {
    latched_ = worst;
    latched_.latched = true;
  }
  if (!faulted()) return worst;

  SafetyVerdict out = latched_;
  if (out.action == SafetyAction::kRampDown) {
    ++ramp_elapsed_;
    if (ramp_elapsed_ > config_.ramp_down_ticks) out.action = SafetyAction::kTorqueOff;
  }
  return out;
}

void SafetySupervisor::apply(const SafetyVerdict& verdict, std::span<double> commands) noexcept {
  switch (verdict.action) {
    case SafetyAction::kOk:
      return;
    case SafetyAction::kClampCommands: {
      const std::size_t n = std::min(commands.size(), motorCount());
      for (std::size_t i = 0; i < n; ++i) {
        const double lim = config_.max_abs_current[i];
        commands[i] = std::isnan(commands[i]) ? 0.0 : std::clamp(commands[i], -lim, lim);
      }
      for (std::size_t i = n; i < commands.size(); ++i) commands[i] = 0.0;
      return;
    }
    case SafetyAction::kRampDown:
      rampDown(commands);
      return;
    case SafetyAction::kTorqueOff:
      std::fill(commands.begin(), commands.end(), 0.0);
      return;
  }
}

void SafetySupervisor::rampDown(std::span<double> commands) noexcept {
  SOFTSHAPE_ASSERT(commands.size() == motorCount());
  const std::size_t n = std::min(commands.size(), motorCount());
  if (latched_.action != SafetyAction::kRampDown || ramp_elapsed_ == 0) {
    std::fill(commands.begin(), commands.end(), 0.0);
    return;
  }
  if (!ramp_captured_) {
    for (std::size_t i = 0; i < n; ++i) {
      const double lim = config_.max_abs_current[i];
      ramp_start_[i] = std::isfinite(commands[i]) ? std::clamp(commands[i], -lim, lim) : 0.0;
    }
    ramp_captured_ = true;
  }
  const double k = static_cast<double>(ramp_elapsed_);
  const double total = static_cast<double>(config_.ramp_down_ticks);
  const double factor = std::max(0.0, 1.0 - k / total);
  for (std::size_t i = 0; i < n; ++i) commands[i] = ramp_start_[i] * factor;
  for (std::size_t i = n; i < commands.size(); ++i) commands[i] = 0.0;
}

void SafetySupervisor::reset() noexcept {
  latched_ = SafetyVerdict{};
  bus_errors_in_row_ = 0;
  ramp_elapsed_ = 0;
  ramp_captured_ = false;
  std::fill(ramp_start_.begin(), ramp_start_.end(), 0.0);
}

}  // namespace softshape::rt
