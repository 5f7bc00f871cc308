#pragma once
// Experiment specifications (docs/experiments.md): what one experiment of the thesis's campaign
// (Table III: SI, M2D, M3D, MG, VP, VI, Vp) runs — robot, controllers with gains, a set-point
// sequence, duration and control rate, a perturbation sweep, sensor noise, model mismatch, seed and
// metric options — parsed from YAML with errors that name file, line, field, value and expectation.
//
// Setup tier: everything here allocates and returns Expected; nothing throws on bad input.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/core/types.hpp"
#include "softshape/loop/sim_backend.hpp"
#include "softshape/model/model.hpp"

namespace softshape::experiment {

/// One controller of an experiment. Gains are scalars (broadcast to every actuated coordinate) or
/// one value per actuated coordinate, in the controller's units (controller.hpp). `deadband` and
/// `reset_integral` hold the values the controller runs with: its own keys, or else the spec's
/// `controller_defaults` (ControllerDefaults), or else none / false.
struct ControllerSpec {
  std::string label;  ///< table label, e.g. "PD", "P-SatI-D s_p"
  std::string law;  ///< control::parseControlLaw name: pd, pid, pdplus, pidplus, psatid-tanh, -poly
  VectorX kp;       ///< K_P [N·m/rad, N/m]
  VectorX kd;       ///< K_D [N·m·s/rad, N·s/m]
  VectorX ki;       ///< K_I [N·m/(rad·s), N/(m·s)]; empty for laws without integral
  int p{2};         ///< exponent of s_p (psatid-poly only)
  /// Half-width of the deadband on ẽ [rad for Δ, m for δL]: one value (every actuated
  /// coordinate) or one per actuated coordinate; empty = none.
  VectorX deadband;
  bool reset_integral{false};       ///< reset the integral at error zero crossings (integral laws)
  bool gravity_compensation{true};  ///< P-SatI-D only: keep G_a(q) of eq. 20
  bool own_deadband{false};         ///< the controller's entry sets `deadband` itself
  bool own_reset_integral{false};   ///< the controller's entry sets `reset_integral` itself
  std::string deadband_where{};     ///< "<source>:<line>:<col>" of its own deadband (messages)
};

/// `controller_defaults:` of a spec or of a variant: values for every controller that does not set
/// the key itself. Unset keys leave the controllers' values as they are.
struct ControllerDefaults {
  std::optional<VectorX> deadband;     ///< [rad, m], one value or one per actuated coordinate
  std::optional<bool> reset_integral;  ///< ignored by the laws without integral (PD, PD+)
  std::string deadband_field{};  ///< field path of `deadband`, e.g. "controller_defaults.deadband"
  std::string deadband_where{};  ///< "<source>:<line>:<col>" of `deadband` (messages)
};

/// A named variant of a spec (`variants: {<name>: {...}}`): overrides of a small set of fields.
/// Each set field replaces the base spec's; `controller_defaults` keys replace the base's
/// `controller_defaults` keys one by one (a controller that sets a key itself keeps it).
struct VariantSpec {
  std::string name;
  std::optional<double> duration;      ///< [s]
  std::optional<double> control_rate;  ///< [Hz]
  std::optional<loop::ControlPath> control_path;
  ControllerDefaults controller_defaults;
};

/// Where the set-point targets live.
enum class TargetCoordinates {
  kActuated,  ///< q̄_a (numActuated, model.actuated_indices order)
  kPassive,   ///< q̄_u (numUnactuated); q̄_a is solved by the underactuated reference solver
};

/// Longest simulated or rig run [s] a spec or a flag may ask for (11.6 days; at 100 Hz 10⁸ ticks,
/// above the loop's own tick limit loop::LoopOptions::max_ticks, which refuses the run clearly).
inline constexpr double kMaxDuration = 1e6;

/// A set-point: `target` is active from `time` [s] until the next one.
struct SetpointSpec {
  double time{0.0};
  VectorX target;
  std::string where{};  ///< "<source>:<line>:<col>" of the target in its file (for messages)
};

/// The perturbation an experiment sweeps over (one case per controller and level).
enum class SweepKind {
  kNone,          ///< one case per controller (SI, M2D, M3D)
  kProportional,  ///< VP: K_P × (1 + level)
  kIntegral,      ///< VI: K_I × (1 + level)
  kGoal,          ///< MG: the single set-point replaced by each goal, gains unchanged
  kExponent,      ///< Vp: p of s_p replaced by each value
};

/// "none", "kp", "ki", "goal", "p".
[[nodiscard]] const char* toString(SweepKind kind) noexcept;

struct SweepSpec {
  SweepKind kind{SweepKind::kNone};
  /// Relative gain changes for kProportional/kIntegral, e.g. −0.20 … +0.20 in 9 levels.
  std::vector<double> levels;
  /// Goals for kGoal (same coordinates and size as the reference targets).
  std::vector<VectorX> goals;
  /// p values for kExponent (integers >= 1).
  std::vector<int> p_values;
  /// Number of cases per controller (1 for kNone).
  [[nodiscard]] std::size_t size() const;
};

/// Additive white Gaussian noise on what the controller sees, drawn per tick from the case's seed
/// (angle_std, length_std [rad, m] on q; angle_rate_std, length_rate_std on q̇; the stack path uses
/// angle_std as the IMU orientation noise).
using NoiseSpec = loop::StateNoise;

/// Model mismatch: the plant's parameters are scaled, the controller keeps the nominal model.
struct MismatchSpec {
  double stiffness_scale{1.0};  ///< plant K × this (> 0)
  double damping_scale{1.0};    ///< plant D × this (> 0)
  double mass_scale{1.0};       ///< plant segment and rigid-body masses and inertias × this (> 0)
  /// Plant tendon offsets (d_x, d_y) × this (> 0): the moment arms the tendons really have, while
  /// the controller's tendon allocation keeps the nominal ones (acts on the stack path only).
  double tendon_offset_scale{1.0};
};

/// A Monte-Carlo distribution of a campaign factor (docs/experiments.md "Campaigns").
enum class Distribution {
  kUniform,          ///< U(low, high)
  kNormal,           ///< N(mean, std²)
  kLogNormal,        ///< ln x ~ N(ln median, sigma²)
  kTruncatedNormal,  ///< N(mean, std²) restricted to [low, high] (rejection)
};
/// "uniform", "normal", "lognormal", "truncated_normal".
[[nodiscard]] const char* toString(Distribution dist) noexcept;

/// One varied field of a campaign: a grid axis (or one list of a zipped axis) with `values`, or a
/// random factor drawn per Monte-Carlo draw from `dist`.
struct FactorSpec {
  std::string path;  ///< e.g. "plant.segments[0].youngs_modulus", "controllers[*].kp", "duration"
  int axis{-1};      ///< grid axis index; −1 = a random factor
  std::vector<double> values;  ///< grid values (axis >= 0)
  Distribution dist{Distribution::kUniform};
  double low{0.0}, high{1.0};      ///< uniform bounds; truncated-normal bounds
  double mean{0.0}, std{1.0};      ///< normal and truncated normal
  double median{1.0}, sigma{0.0};  ///< lognormal: ln x ~ N(ln median, sigma²)
  std::string where{};             ///< "<source>:<line>:<col>" of the path (messages)
  std::string field{};             ///< the path's spec field, e.g. "campaign.grid[0].path"
};

/// Pass criteria of a campaign case, per tabulated segment and step (the worst counts): settled
/// within the record, |steady-state error| and overshoot within bounds [% of the step], settling
/// time within `settling_time` [s]. A case that failed to run does not pass.
struct CriteriaSpec {
  double steady_state_error{10.0};  ///< [%] (the thesis's 10 % threshold, §VI)
  double overshoot{10.0};           ///< [%]
  double settling_time{1e300};      ///< [s]; default: any time within the record
  bool settled{true};               ///< require the band to be reached and kept
};

/// `campaign:` of a spec: any-field grids (cartesian product over axes, zipped lists within an
/// axis) × Monte-Carlo draws, and pass criteria.
struct CampaignSpec {
  std::vector<FactorSpec> factors;      ///< grid factors (axis order) then random factors
  std::vector<std::size_t> axis_sizes;  ///< values per grid axis
  std::size_t draws{0};                 ///< Monte-Carlo draws per grid point (0 = no random part)
  std::optional<CriteriaSpec> criteria;
  [[nodiscard]] bool empty() const { return factors.empty() && !criteria; }
  /// Grid points × draws (1 without factors).
  [[nodiscard]] std::size_t scenarios() const;
};

/// Which coordinates of a segment enter its table cell (combineWorst over them).
enum class MetricCoordinates {
  kBending,  ///< Δx, Δy only (default; δL is regulated but not tabulated)
  kAll,      ///< Δx, Δy, δL
};

struct MetricSpec {
  double band_fraction{0.02};  ///< settling band, fraction of the step
  double angle_floor{1e-4};    ///< band floor, zero-step threshold, overshoot floor on angles [rad]
  double length_floor{1e-5};   ///< ... on lengths [m]
  double steady_state_fraction{0.1};
  bool settle_at_target{true};  ///< band centred on r (default) instead of y_ss
  bool peak_is_settling{true};  ///< without overshoot, peak time = settling time (Tables IV–V)
  MetricCoordinates coordinates{MetricCoordinates::kBending};
};

/// Which control path a case runs (loop/backend.hpp): kTorque, the controller sees q, q̇ (+
/// NoiseSpec noise) and its τ_a is applied as a generalised force; kStack, the whole
/// control::ControlStack on simulated IMU quaternions (sim::ImuModel, white noise of
/// NoiseSpec::angle_std, no bias/drift) and quantised motor encoders (4096 counts/rev) → motor
/// currents [LSB] → the plant's motor model (current quantum and limit, optional speed limit).
using ControlPath = loop::ControlPath;

/// The backend a campaign's cases run on ("sim", "virtual", "devices").
enum class ExperimentBackend { kSim, kVirtual, kDevices };
[[nodiscard]] const char* toString(ExperimentBackend backend) noexcept;
[[nodiscard]] Expected<ExperimentBackend> experimentBackendFromName(const std::string& name);

/// A complete experiment.
struct ExperimentSpec {
  std::string id;            ///< e.g. "SI"
  std::string title;         ///< free text for the table title
  std::string robot{"sv1"};  ///< built-in robot name or robot YAML path
  std::string source;        ///< where the spec came from (file name or "builtin:m1_si")
  TargetCoordinates target_coordinates{TargetCoordinates::kActuated};
  std::vector<SetpointSpec> reference;   ///< strictly increasing times, first at 0
  double duration{5.0};                  ///< simulated time [s], > last set-point time
  double control_rate{100.0};            ///< [Hz]
  std::string integrator{"rosenbrock"};  ///< rosenbrock, sdirk, cvode, rk4, implicit-euler
  double rtol{1e-5};  ///< relative tolerance of the error-controlled integrators; atol = 1e-3 rtol
  std::vector<ControllerSpec> controllers;
  SweepSpec sweep;
  CampaignSpec campaign;  ///< any-field grids and Monte-Carlo draws (empty: none)
  NoiseSpec noise;
  MismatchSpec mismatch;
  std::uint64_t seed{1};
  MetricSpec metrics;
  ControlPath control_path{ControlPath::kTorque};
  /// Where the cases run: the simulated robot in process (default), the emulated rig in real time
  /// (the real drivers over pseudo-terminals to twin::DigitalTwinDevices) or the rig of
  /// `rig_file`. Set by `softshape experiment --backend`; the last two need the stack path.
  ExperimentBackend backend{ExperimentBackend::kSim};
  std::string rig_file;  ///< rig.yaml of the devices backend
  /// kStack path: the motor's torque–speed line (PlantOptions::speed_limit); on by default.
  bool motor_speed_limit{true};
  /// kStack path: the "ideal actuator" variant: no stall-torque cap and no torque–speed line
  /// (PlantOptions both off; the device current limit stays). Default false: the real motor
  /// (docs/actuators.md).
  bool ideal_actuator{false};
  /// Times [s] at which the backbone is sampled for the 3-D plots.
  std::vector<double> snapshot_times;
  /// A run stops as "diverged" when some |Δ| exceeds this [rad] or |δL| exceeds 0.5·L0.
  double divergence_angle{6.0};
  /// `controller_defaults:` (after a selected variant's keys replaced the base's).
  ControllerDefaults controller_defaults;
  /// The variants the spec declares, in file order (all checked when the spec is parsed).
  std::vector<VariantSpec> variants;
  /// The variant this spec is (selectVariant), empty for the spec as written.
  std::string variant;
};

/// Parses an experiment from YAML text; `source` names it in error messages. Errors are
/// "<source>:<line>:<col>: field '<path>': <what>: expected <expectation>", one per line.
[[nodiscard]] Expected<ExperimentSpec> parseExperimentYaml(const std::string& text,
                                                           const std::string& source);
/// The spec with its variant `name` applied (ExperimentSpec::variant = name). Error when the spec
/// declares no such variant: "<source>: variant '<name>': expected one of plain, ... (the variants
/// the spec declares)" (or "... declares no variants").
[[nodiscard]] Expected<ExperimentSpec> selectVariant(const ExperimentSpec& spec,
                                                     const std::string& name);
/// Checks a parsed spec against the robot it runs on: every target (reference and sweep goals)
/// has one entry per actuated coordinate (or per passive one with `targets: passive`), and every
/// deadband (the controllers', `controller_defaults`', each variant's) has one entry or one per
/// actuated coordinate. Error "<file>:<line>:<col>: field 'reference[0].target': 2 entries:
/// expected 3 (S1.dx, S1.dy, S1.dL of sv1)". Run before a campaign: bad input is refused before
/// anything runs.
[[nodiscard]] Status checkSpecForModel(const ExperimentSpec& spec, const Model& model);

/// Reads and parses a file. A `robot` that is not a built-in name is a robot file, and a relative
/// path is taken relative to the spec file's folder (so a spec and its robot move together).
[[nodiscard]] Expected<ExperimentSpec> parseExperimentFile(const std::string& path);

/// Built-in experiment ids in campaign order: SI, M2D, M3D, MG, VP, VI, Vp.
[[nodiscard]] const std::vector<std::string>& builtinExperimentIds();
/// The built-in spec `id` (case-sensitive as above, "vp"/"VP" distinguished) of model `model`
/// (1 = M1 on SV1, 2 = M2 on SV2), as written (no named variant applied).
[[nodiscard]] Expected<ExperimentSpec> builtinExperiment(const std::string& id, int model);
/// YAML text of a built-in spec (for `--print-spec` and docs).
[[nodiscard]] Expected<std::string> builtinExperimentText(const std::string& id, int model);

}  // namespace softshape::experiment
