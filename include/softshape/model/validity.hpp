#pragma once
// Where the model is valid (docs/model.md §8): the states (q, q̇) the PCC equations may be
// evaluated at, and the plausible ranges of the physical parameters a robot file or a
// RobotDescription may give. The robot file reader and buildModel() refuse parameters outside the
// ranges; checkState() refuses a state outside the domain (set-up tier, with a message);
// findStateFault() is the allocation-free per-tick check the closed loop's divergence watch uses.

#include <cmath>
#include <numbers>
#include <string>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"

namespace softshape {

struct Model;

/// A range of a physical parameter in SI units: [lo, hi], or (lo, hi] when lo_open.
struct ParameterRange {
  double lo{};
  double hi{};
  bool lo_open{false};
  [[nodiscard]] bool contains(double x) const noexcept {
    return std::isfinite(x) && (lo_open ? x > lo : x >= lo) && x <= hi;
  }
};

/// Plausible ranges of the physical parameters (docs/model.md §8, robots/README.md): wide enough
/// for any soft or rigid continuum robot a person builds, narrow enough to catch a wrong unit or a
/// typo by orders of magnitude.
namespace plausible {
inline constexpr ParameterRange kRestLength{1e-3, 10.0};    ///< segment rest length L0 [m]
inline constexpr ParameterRange kRadius{1e-4, 1.0};         ///< segment radius r [m]
inline constexpr ParameterRange kDensity{10.0, 25'000.0};   ///< segment mass / (π r² L0) [kg/m³]
inline constexpr ParameterRange kYoungsModulus{1e2, 1e12};  ///< E [Pa]
inline constexpr ParameterRange kDampingTime{0.0, 100.0};   ///< Kelvin–Voigt η [s]
/// Entries of an explicit damping diagonal [N·m·s/rad, N·m·s/rad, N·s/m].
inline constexpr ParameterRange kDampingEntry{0.0, 1e8};
/// Entries of an identified stiffness diagonal [N·m/rad, N·m/rad, N/m].
inline constexpr ParameterRange kStiffnessEntry{0.0, 1e12, true};
inline constexpr ParameterRange kBodyMass{0.0, 1000.0};  ///< rigid body mass [kg]
inline constexpr double kMaxBodyOffset = 10.0;           ///< |com|, |mount translation| [m]
inline constexpr double kMaxGravity = 100.0;             ///< |g| [m/s²]
}  // namespace plausible

/// The validity domain of the configuration (docs/model.md §8), per segment.
namespace validity {
/// |Δ| = √(Δx² + Δy²) [rad]: at most one full turn.
inline constexpr double kMaxBending = 2.0 * std::numbers::pi;
/// L0 + δL >= kMinLengthRatio · L0.
inline constexpr double kMinLengthRatio = 0.1;
/// L0 + δL <= kMaxLengthRatio · L0.
inline constexpr double kMaxLengthRatio = 10.0;
}  // namespace validity

/// Why a state is outside the validity domain.
enum class StateFault {
  kNone,
  kNotFinite,  ///< a coordinate or velocity is NaN or infinite
  kBending,    ///< |Δ| of a segment > validity::kMaxBending
  kTooShort,   ///< L0 + δL < validity::kMinLengthRatio · L0 (includes L <= 0)
  kTooLong,    ///< L0 + δL > validity::kMaxLengthRatio · L0
};

/// The first problem found, base to tip.
struct StateCheck {
  StateFault fault{StateFault::kNone};
  int coordinate{-1};    ///< index into q of the offending coordinate
  bool velocity{false};  ///< kNotFinite: the velocity q̇[coordinate], not q[coordinate]
  int segment{-1};       ///< its segment
  double value{0.0};     ///< q[coordinate] (or q̇[coordinate])
  double measure{0.0};   ///< kBending: |Δ| [rad]; kTooShort, kTooLong: L0 + δL [m]
  [[nodiscard]] bool ok() const noexcept { return fault == StateFault::kNone; }
};

/// Checks q (and q̇ unless it is empty) against the validity domain. noexcept, no allocation.
[[nodiscard]] StateCheck findStateFault(const Model& model,
                                        const ConstVectorRef& q,
                                        const ConstVectorRef& qdot) noexcept;

/// One line for a fault, e.g. "S1.dL = -0.09 m: segment length L0 + δL = 0.005 m: expected
/// 0.0095..0.95 m (L0/10..10 L0, the model's validity domain, docs/model.md §8)". Empty for kNone.
[[nodiscard]] std::string describeStateFault(const Model& model, const StateCheck& check);

/// The state as "(S1.dx 0.1, S1.dy 0, S1.dL -0.09)" for messages.
[[nodiscard]] std::string describeState(const Model& model, const ConstVectorRef& q);

/// Set-up tier: an Error naming the coordinate, its value and the domain when q (size nq, finite,
/// every segment's |Δ| and length in the domain) is outside it.
[[nodiscard]] Status checkState(const Model& model, const ConstVectorRef& q);
/// The same, and q̇ (size nq) finite.
[[nodiscard]] Status checkState(const Model& model,
                                const ConstVectorRef& q,
                                const ConstVectorRef& qdot);

}  // namespace softshape
