#pragma once
// SimBackend: the in-process simulated robot as a closed-loop backend — the plant (sim::Plant of a
// possibly mismatched model, with the one motor model), its integrator over each zero-order hold,
// and the sensor models: IMU quaternions (sim::ImuModel) and quantised motor encoders
// (sim::EncoderModel) for the stack path, the state plus white noise for the torque path.
// Deterministic: every random draw comes from the seed.

#include <cstdint>
#include <memory>
#include <random>
#include <vector>

#include "softshape/loop/backend.hpp"
#include "softshape/model/data.hpp"
#include "softshape/model/model.hpp"
#include "softshape/sensing/encoders.hpp"
#include "softshape/sim/integrator.hpp"
#include "softshape/sim/plant.hpp"
#include "softshape/sim/sensors.hpp"

namespace softshape::loop {

/// White Gaussian noise added to the state the controller sees on the torque path.
struct StateNoise {
  double angle_std{0.0};        ///< on Δx, Δy [rad]
  double length_std{0.0};       ///< on δL [m]
  double angle_rate_std{0.0};   ///< on Δ̇x, Δ̇y [rad/s]
  double length_rate_std{0.0};  ///< on δ̇L [m/s]
};

struct SimBackendOptions {
  sim::IntegratorKind integrator{sim::kDefaultIntegrator};
  sim::IntegratorOptions integrator_options{};
  sim::PlantOptions plant{};
  StateNoise state_noise{};  ///< torque path
  /// Stack path: the IMU model of every IMU (noise, bias, drift, fusion rate).
  sim::ImuModelOptions imu{0.0, 0.0, 0.0, 100.0};
  std::uint64_t seed{1};
  /// Initial state x = (q, q̇) (2 nq); empty = straight and at rest.
  VectorX initial_state{};
};

class SimBackend final : public Backend {
 public:
  /// `plant_model` (the simulated robot, may differ from the controller's model by a mismatch)
  /// must outlive the backend. Errors name the problem (bad initial state, motor layout).
  [[nodiscard]] static Expected<std::unique_ptr<SimBackend>> create(
      const Model& plant_model, const SimBackendOptions& options);

  [[nodiscard]] std::string_view name() const noexcept override { return "sim"; }
  [[nodiscard]] bool realTime() const noexcept override { return false; }
  [[nodiscard]] Status start(const Model& controller_model, ControlPath path) override;
  StageStatus read(double t, Reading& reading) noexcept override;
  StageStatus write(double t, const Command& command, Applied& applied) noexcept override;
  /// The hold's average applied tension: the trapezoid of the applied tensions at its start and
  /// end states (the held tension through the torque–speed line; exact without the line, where the
  /// tension is constant over the hold).
  bool appliedOverHold(Applied& applied) noexcept override;
  StageStatus advance(double t, double t_next) noexcept override;
  [[nodiscard]] std::string failureMessage() const override { return failure_; }

  [[nodiscard]] const sim::State& state() const noexcept { return x_; }
  [[nodiscard]] const sim::Plant& plant() const noexcept { return plant_; }
  [[nodiscard]] const sim::Integrator& integrator() const noexcept { return *integrator_; }
  [[nodiscard]] const SimBackendOptions& options() const noexcept { return options_; }
  /// Control intervals since construction in which an actuator limit bound, per kind: the goal
  /// current at ±current_limit (write), a tension capped at the stall torque (write), the
  /// torque–speed line lowering a tension at the state the interval ends in (advance).
  [[nodiscard]] const sim::SaturationCounts& saturation() const noexcept { return saturation_; }

 private:
  SimBackend(const Model& plant_model, const SimBackendOptions& options, TendonEncoderMap encoders);

  const Model* model_;
  SimBackendOptions options_;
  sim::Plant plant_;
  std::unique_ptr<sim::Integrator> integrator_;
  TendonEncoderMap encoders_;
  sim::EncoderModel encoder_{};
  std::vector<sim::ImuModel> imus_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> normal_{0.0, 1.0};
  Data data_;
  sim::Input input_;
  sim::State x_;
  VectorX applied_start_;    ///< tensions applied at the start of the current hold [N] (write())
  VectorX applied_sum_;      ///< the hold's average applied tension, accumulated by advance() [N]
  sim::State x_hold_start_;  ///< x_ at the start of the last advance(), for the failure message
  ControlPath path_{ControlPath::kStack};
  sim::SaturationCounts saturation_{};
  bool hold_end_known_{false};
  bool speed_bound_at_start_{false};  ///< a tendon on the torque–speed line at the hold's start
  /// Sub-intervals of a hold over which advance() averages the applied tension when the
  /// torque–speed line is on: 20 (0.5 ms at 100 Hz) leaves < 1e-3 of η on the stack-path
  /// identification test (10: 2e-3; the hold's end state alone: 2.5e-2).
  static constexpr int kSubHolds = 20;  ///< advance() ended the hold begun by the last write()
  std::string failure_;
};

}  // namespace softshape::loop
