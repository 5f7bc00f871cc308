#pragma once
// Experiment spec writer: an ExperimentSpec as YAML text that parseExperimentYaml() reads back to
// the same spec (the writer of `softshape tune --out`). Emitted with yaml-cpp's YAML::Emitter;
// numbers in their shortest round-trip form, so every double reads back bit for bit.
//
// Setup tier: allocates, returns Expected; nothing throws on bad input.

#include <string>

#include "softshape/core/expected.hpp"
#include "softshape/experiment/spec.hpp"

namespace softshape::experiment {

/// YAML text of `spec`: id, title, robot, targets, reference, duration, control_rate, integrator,
/// rtol, control_path, motor_speed_limit, ideal_actuator, seed, divergence_angle, snapshot_times
/// (when any), noise and mismatch (when not the defaults) and the controllers (label, law, kp, kd,
/// ki for integral laws, p for psatid-poly, deadband / reset_integral / gravity_compensation when
/// not the defaults). `header_comment` (may hold several lines) is written first, every line as a
/// "# " comment. Specs the writer cannot express are refused with an Error naming the field: a
/// sweep other than none, metric options other than the defaults, a backend other than sim (a
/// command-line choice, not a spec key), non-finite numbers, an empty reference or controller
/// list.
[[nodiscard]] Expected<std::string> experimentYaml(const ExperimentSpec& spec,
                                                   const std::string& header_comment = {});

}  // namespace softshape::experiment
