#include "softshape/control/controller.hpp"

#include <cmath>
#include <limits>
#include <sstream>

#include "softshape/dynamics/dynamics.hpp"

namespace softshape::control {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

struct LawName {
  ControlLaw law;
  const char* name;
};
constexpr LawName kLawNames[] = {
    {ControlLaw::kPd, "pd"},
    {ControlLaw::kPid, "pid"},
    {ControlLaw::kPdPlus, "pdplus"},
    {ControlLaw::kPidPlus, "pidplus"},
    {ControlLaw::kPSatIDTanh, "psatid-tanh"},
    {ControlLaw::kPSatIDPoly, "psatid-poly"},
};

bool isPSatID(ControlLaw law) {
  return law == ControlLaw::kPSatIDTanh || law == ControlLaw::kPSatIDPoly;
}

std::string actuatedList(const Model& model) {
  std::string out;
  for (std::size_t i = 0; i < model.actuated_indices.size(); ++i) {
    if (i > 0) out += ", ";
    out += model.coordinateName(model.actuated_indices[i]);
  }
  return out;
}

enum class Range { kPositive, kNonNegative, kPositiveOrInf };

// Broadcasts `in` (size 1 or n_a; size 0 → `fallback` if given) into `out` and checks its range.
Status broadcast(const Model& model,
                 const char* name,
                 const VectorX& in,
                 Range range,
                 const double* fallback,
                 VectorX& out) {
  const Index n = model.numActuated();
  if (in.size() == 0 && fallback != nullptr) {
    out = VectorX::Constant(n, *fallback);
    return Status::ok();
  }
  if (in.size() != 1 && in.size() != n) {
    std::ostringstream os;
    os << name << " has " << in.size() << " entries: expected 1 (broadcast) or " << n
       << " (the actuated coordinates " << actuatedList(model) << ")";
    return Error{os.str()};
  }
  out = in.size() == 1 ? VectorX::Constant(n, in[0]) : in;
  for (Index i = 0; i < n; ++i) {
    const double v = out[i];
    bool ok = false;
    const char* expected = "";
    switch (range) {
      case Range::kPositive:
        ok = std::isfinite(v) && v > 0.0;
        expected = "a finite value > 0";
        break;
      case Range::kNonNegative:
        ok = std::isfinite(v) && v >= 0.0;
        expected = "a finite value >= 0";
        break;
      case Range::kPositiveOrInf:
        ok = !std::isnan(v) && v > 0.0;
        expected = "a value > 0 (inf allowed)";
        break;
    }
    if (!ok) {
      std::ostringstream os;
      os << name << "[" << model.coordinateName(model.actuated_indices[static_cast<std::size_t>(i)])
         << "] = " << v << ": expected " << expected;
      return Error{os.str()};
    }
  }
  return Status::ok();
}

}  // namespace

const char* toString(ControlLaw law) noexcept {
  for (const auto& entry : kLawNames) {
    if (entry.law == law) return entry.name;
  }
  return "unknown";
}

Expected<ControlLaw> parseControlLaw(std::string_view name) {
  for (const auto& entry : kLawNames) {
    if (name == entry.name) return entry.law;
  }
  std::string msg = "controller '" + std::string(name) + "' is unknown: expected one of";
  for (const auto& entry : kLawNames) msg += std::string(" ") + entry.name;
  return Error{msg};
}

bool hasIntegral(ControlLaw law) noexcept {
  return law == ControlLaw::kPid || law == ControlLaw::kPidPlus || isPSatID(law);
}

const char* toString(ControlStatus status) noexcept {
  switch (status) {
    case ControlStatus::kOk:
      return "ok";
    case ControlStatus::kIntegralLimited:
      return "integral limited";
    case ControlStatus::kNonFiniteInput:
      return "non-finite input";
    case ControlStatus::kSizeMismatch:
      return "size mismatch";
  }
  return "unknown";
}

Expected<ControllerParams> makeControllerParams(const Model& model,
                                                const ControllerConfig& config) {
  if (model.numActuated() == 0) {
    return Error{"model '" + model.name + "' has no actuated coordinates: nothing to control"};
  }
  ControllerParams p;
  p.law = config.law;
  p.num_actuated = model.numActuated();
  const std::string law = toString(config.law);
  if (auto s = broadcast(model, "kp", config.kp, Range::kPositive, nullptr, p.kp); !s) {
    return Error{law + ": " + s.message()};
  }
  if (auto s = broadcast(model, "kd", config.kd, Range::kNonNegative, nullptr, p.kd); !s) {
    return Error{law + ": " + s.message()};
  }
  if (hasIntegral(config.law)) {
    if (auto s = broadcast(model, "ki", config.ki, Range::kPositive, nullptr, p.ki); !s) {
      return Error{law + ": " + s.message()};
    }
  } else {
    p.ki = VectorX::Zero(p.num_actuated);
  }
  if (config.law == ControlLaw::kPSatIDPoly && config.p < 1) {
    return Error{law + ": p = " + std::to_string(config.p) + ": expected an integer >= 1"};
  }
  p.p = config.p;
  p.saturation =
      config.law == ControlLaw::kPSatIDPoly ? SaturationKind::kPolynomial : SaturationKind::kTanh;
  const double one = 1.0;
  const double zero = 0.0;
  const double inf = kInf;
  if (auto s = broadcast(model,
                         "saturation_scale",
                         config.saturation_scale,
                         Range::kPositive,
                         &one,
                         p.saturation_scale);
      !s) {
    return Error{law + ": " + s.message()};
  }
  if (auto s =
          broadcast(model, "deadband", config.deadband, Range::kNonNegative, &zero, p.deadband);
      !s) {
    return Error{law + ": " + s.message()};
  }
  p.anti_windup = config.anti_windup;
  if (config.anti_windup != AntiWindup::kNone && hasIntegral(config.law) &&
      config.integral_limit.size() == 0) {
    return Error{law + ": integral_limit is required when anti-windup is enabled"};
  }
  if (auto s = broadcast(model,
                         "integral_limit",
                         config.integral_limit,
                         Range::kPositiveOrInf,
                         &inf,
                         p.integral_limit);
      !s) {
    return Error{law + ": " + s.message()};
  }
  p.reset_integral_on_zero_crossing = config.reset_integral_on_zero_crossing;
  switch (config.law) {
    case ControlLaw::kPd:
    case ControlLaw::kPid:
      break;
    case ControlLaw::kPdPlus:
    case ControlLaw::kPidPlus:
      p.gravity_compensation = true;
      p.elasticity_compensation = true;
      break;
    case ControlLaw::kPSatIDTanh:
    case ControlLaw::kPSatIDPoly:
      p.gravity_compensation = config.psatid_gravity_compensation;
      break;
  }
  return p;
}

ControllerState::ControllerState(const Model& model) : ControllerState(model.numActuated()) {}

ControllerState::ControllerState(int num_actuated)
    : integral(VectorX::Zero(num_actuated)),
      last_error_sign(VectorX::Zero(num_actuated)),
      error(VectorX::Zero(num_actuated)) {}

void ControllerState::reset() noexcept {
  integral.setZero();
  last_error_sign.setZero();
  error.setZero();
}

ControlStatus compute(const Model& model,
                      Data& data,
                      const ControllerParams& params,
                      ControllerState& state,
                      const ConstVectorRef& q,
                      const ConstVectorRef& qdot,
                      const ConstVectorRef& q_bar_a,
                      double dt,
                      VectorRef tau_a) noexcept {
  const Index n = params.num_actuated;
  if (tau_a.size() != n) return ControlStatus::kSizeMismatch;
  if (model.numActuated() != n || q.size() != model.nq || qdot.size() != model.nq ||
      q_bar_a.size() != n || state.integral.size() != n || state.last_error_sign.size() != n ||
      state.error.size() != n || params.kp.size() != n || !isConsistent(model, data)) {
    tau_a.setZero();
    return ControlStatus::kSizeMismatch;
  }
  if (!std::isfinite(dt) || dt < 0.0 || !q.allFinite() || !qdot.allFinite() ||
      !q_bar_a.allFinite()) {
    tau_a.setZero();
    return ControlStatus::kNonFiniteInput;
  }
  if (params.gravity_compensation) computeGravity(model, data, q);

  const bool integral_law = hasIntegral(params.law);
  const bool saturated = isPSatID(params.law);
  bool limited = false;
  for (Index i = 0; i < n; ++i) {
    const auto k = static_cast<Index>(model.actuated_indices[static_cast<std::size_t>(i)]);
    double e = q_bar_a[i] - q[k];
    if (std::abs(e) < params.deadband[i]) e = 0.0;
    state.error[i] = e;
    double t = params.kp[i] * e - params.kd[i] * qdot[k];
    if (integral_law) {
      const double sign = e > 0.0 ? 1.0 : (e < 0.0 ? -1.0 : 0.0);
      if (sign != 0.0) {
        if (params.reset_integral_on_zero_crossing && state.last_error_sign[i] != 0.0 &&
            sign != state.last_error_sign[i]) {
          state.integral[i] = 0.0;
        }
        state.last_error_sign[i] = sign;
      }
      const double rate =
          saturated ? saturateScaled(params.saturation, params.p, params.saturation_scale[i], e)
                    : e;
      const double increment = dt * rate;
      const double bound = params.integral_limit[i] / params.ki[i];  // on the state I
      double& integral = state.integral[i];
      switch (params.anti_windup) {
        case AntiWindup::kNone:
          integral += increment;
          break;
        case AntiWindup::kClamp:
          integral += increment;
          if (integral > bound) {
            integral = bound;
            limited = true;
          } else if (integral < -bound) {
            integral = -bound;
            limited = true;
          }
          break;
        case AntiWindup::kConditional: {
          const double next = integral + increment;
          if (std::abs(next) > bound && next * increment > 0.0) {
            limited = true;  // at the bound and pushing outwards: hold
          } else {
            integral = next;
          }
          break;
        }
      }
      t += params.ki[i] * integral;
    }
    if (params.gravity_compensation) t += data.G[k];
    if (params.elasticity_compensation) t += model.stiffness[k] * q_bar_a[i];
    tau_a[i] = t;
  }
  return limited ? ControlStatus::kIntegralLimited : ControlStatus::kOk;
}

void scatterActuated(const Model& model, const ConstVectorRef& tau_a, VectorRef tau_full) noexcept {
  tau_full.setZero();
  for (std::size_t i = 0; i < model.actuated_indices.size(); ++i) {
    tau_full[model.actuated_indices[i]] = tau_a[static_cast<Index>(i)];
  }
}

void gatherActuated(const Model& model, const ConstVectorRef& x, VectorRef x_a) noexcept {
  for (std::size_t i = 0; i < model.actuated_indices.size(); ++i) {
    x_a[static_cast<Index>(i)] = x[model.actuated_indices[i]];
  }
}

}  // namespace softshape::control
