// SimulatedRobot in real time: the robot integrates on a thread of its own and the emulators only
// read its published state or queue commands. Driven by a hand-moved clock whose sleepUntil()
// blocks until the test moves time past the deadline, so the thread's work is deterministic.

#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <gtest/gtest.h>
#include <mutex>
#include <optional>
#include <thread>

#include "softshape/model/robot_file.hpp"
#include "softshape/twin/simulated_robot.hpp"

namespace softshape::twin {
namespace {

/// A clock the test moves; sleepUntil() blocks until the time reaches the deadline (or release()).
class HandClock final : public Clock {
 public:
  [[nodiscard]] TimePoint now() const noexcept override {
    const std::lock_guard lock(mutex_);
    return now_;
  }
  void sleepUntil(TimePoint deadline) noexcept override {
    std::unique_lock lock(mutex_);
    ++sleepers_;
    cv_.notify_all();
    cv_.wait(lock, [&] { return released_ || (!held_ && now_ >= deadline); });
    --sleepers_;
  }
  void setSeconds(double t_s) {
    const std::lock_guard lock(mutex_);
    now_ = TimePoint(std::chrono::duration_cast<Duration>(std::chrono::duration<double>(t_s)));
    cv_.notify_all();
  }
  /// While held, sleepers stay asleep whatever the time.
  void hold(bool held) {
    const std::lock_guard lock(mutex_);
    held_ = held;
    cv_.notify_all();
  }
  /// Blocks until a thread sleeps on the clock (10 s at most).
  bool waitForSleeper() {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, std::chrono::seconds(10), [&] { return sleepers_ > 0; });
  }
  void release() {
    const std::lock_guard lock(mutex_);
    released_ = true;
    cv_.notify_all();
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  TimePoint now_{};
  int sleepers_{0};
  bool held_{false};
  bool released_{false};
};

Model sv2() {
  return buildModel(loadRobot("sv2").value()).value();
}

/// A real-time robot on a HandClock; the clock is released before the robot stops.
struct RealTimeRobot {
  explicit RealTimeRobot(const Model& model) {
    robot.emplace(model);
    robot->startRealTime(clock);
  }
  ~RealTimeRobot() {
    clock.release();
    robot.reset();
  }
  RealTimeRobot(const RealTimeRobot&) = delete;
  RealTimeRobot& operator=(const RealTimeRobot&) = delete;
  RealTimeRobot(RealTimeRobot&&) = delete;
  RealTimeRobot& operator=(RealTimeRobot&&) = delete;

  /// Moves the clock to t_s and waits (10 s at most) until the robot has published time t_s.
  bool runTo(double t_s) {
    clock.setSeconds(t_s);
    const auto t0 = std::chrono::steady_clock::now();
    while (robot->time() < t_s - 1e-12) {
      if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(10)) return false;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    return true;
  }

  HandClock clock;
  std::optional<SimulatedRobot> robot;
};

/// q at t_end of a lockstep robot given `current_a` on motor 0 at t_cmd.
VectorX lockstepRun(const Model& model, double t_cmd, double current_a, double t_end) {
  SimulatedRobotOptions o;
  o.lockstep = true;
  SimulatedRobot robot(model, o);
  robot.stepTo(t_cmd);
  robot.setCommandedCurrent(0, current_a);
  robot.stepTo(t_end);
  return robot.configuration();
}

TEST(SimulatedRobotRealTime, ACommandTakesEffectAtTheTimeItWasGiven) {
  const Model model = sv2();
  RealTimeRobot rt(model);
  ASSERT_TRUE(rt.runTo(0.05));
  ASSERT_TRUE(rt.clock.waitForSleeper());
  // Given at 0.1234 s while the thread sleeps, and found by it only at 0.3 s: it must still act
  // from 0.1234 s on (not from 0.05 s, where the state was, nor from 0.3 s, where the thread is).
  rt.clock.hold(true);
  rt.clock.setSeconds(0.1234);
  rt.robot->setCommandedCurrent(0, 0.05);
  EXPECT_DOUBLE_EQ(rt.robot->motorSample(0).current_a, 0.05);  // the device reports it at once
  EXPECT_NEAR(rt.robot->time(), 0.05, 1e-12);
  rt.clock.setSeconds(0.3);
  rt.clock.hold(false);
  ASSERT_TRUE(rt.runTo(0.3));
  EXPECT_NEAR(rt.robot->time(), 0.3, 1e-12);
  const VectorX q = rt.robot->configuration();

  const VectorX q_ref = lockstepRun(model, 0.1234, 0.05, 0.3);
  const VectorX q_late = lockstepRun(model, 0.1234 + 0.002, 0.05, 0.3);
  // The real-time run integrates in 1 ms slices, the reference in two intervals: the integrator's
  // tolerance apart. Applying the command one 2 ms slice late moves q by far more.
  EXPECT_LT((q - q_ref).norm(), 1e-5) << "q = " << q.transpose() << "\nref = " << q_ref.transpose();
  EXPECT_GT((q_late - q_ref).norm(), 1e-4);
  EXPECT_GT(q[0], 0.005);  // it did bend toward the pulled tendon
  EXPECT_EQ(rt.robot->lateCommands(), 0);
  EXPECT_EQ(rt.robot->integrationFailures(), 0);
}

TEST(SimulatedRobotRealTime, ReadsReturnThePublishedStateWithoutWaitingForTheClock) {
  const Model model = sv2();
  RealTimeRobot rt(model);
  rt.robot->setCommandedCurrent(0, 0.05);
  ASSERT_TRUE(rt.runTo(0.2));
  ASSERT_TRUE(rt.clock.waitForSleeper());  // the thread waits for the clock: nothing moves
  const VectorX q = rt.robot->configuration();
  rt.robot->advanceTo(0.4);  // an emulator's time is not the robot's: a no-op in real time
  EXPECT_NEAR(rt.robot->time(), 0.2, 1e-12);
  EXPECT_EQ((rt.robot->configuration() - q).norm(), 0.0);
  EXPECT_GT(q[0], 0.005);
}

TEST(SimulatedRobotRealTime, AReadExtrapolatesThePublishedStateToTheClockOverTwoSlicesAtMost) {
  const Model model = sv2();
  RealTimeRobot rt(model);
  rt.robot->setCommandedCurrent(0, 0.05);
  ASSERT_TRUE(rt.runTo(0.05));  // mid-transient: S1 bends fast
  ASSERT_TRUE(rt.clock.waitForSleeper());
  const double angle_pub = rt.robot->motorSample(0).angle_rad;
  const Quaternion imu_pub = rt.robot->imuOrientation(0);

  SimulatedRobotOptions o;
  o.lockstep = true;
  SimulatedRobot ref(model, o);
  ref.setCommandedCurrent(0, 0.05);
  ref.stepTo(0.05);
  EXPECT_NEAR(angle_pub, ref.motorSample(0).angle_rad, 1e-7);
  ref.stepTo(0.0508);
  const double angle_true = ref.motorSample(0).angle_rad;
  const Quaternion imu_true = ref.imuOrientation(0);
  ASSERT_GT(std::abs(angle_true - angle_pub), 1e-4);  // the state moves within the 0.8 ms

  rt.clock.hold(true);  // the thread stays at 0.05 s while the clock reads 0.0508 s
  rt.clock.setSeconds(0.0508);
  const double angle_read = rt.robot->motorSample(0).angle_rad;
  const Quaternion imu_read = rt.robot->imuOrientation(0);
  EXPECT_LT(std::abs(angle_read - angle_true), 0.05 * std::abs(angle_true - angle_pub));
  EXPECT_LT(imu_read.angularDistance(imu_true), 0.05 * imu_pub.angularDistance(imu_true));
  // 10 ms behind (more than two 1 ms slices): the last state, as it is.
  rt.clock.setSeconds(0.06);
  EXPECT_EQ(rt.robot->motorSample(0).angle_rad, angle_pub);
  EXPECT_EQ(rt.robot->imuOrientation(0).coeffs(), imu_pub.coeffs());
  rt.clock.hold(false);
}

TEST(SimulatedRobotRealTime, CommandsBeyondTheQueueApplyLateButTheLatestWins) {
  const Model model = sv2();
  RealTimeRobot rt(model);
  ASSERT_TRUE(rt.clock.waitForSleeper());  // the thread sleeps until the clock moves
  constexpr int kCommands = 600;
  for (int i = 0; i < kCommands; ++i) {
    const double a = i + 1 == kCommands ? 0.05 : 0.001 * (i % 7);
    rt.robot->setCommandedCurrent(0, a);
  }
  EXPECT_EQ(rt.robot->lateCommands(), kCommands - 512);
  ASSERT_TRUE(rt.runTo(0.2));
  // All given at t = 0: the queued ones in order, then the latest one that found the queue full.
  const VectorX q_ref = lockstepRun(model, 0.0, 0.05, 0.2);
  EXPECT_LT((rt.robot->configuration() - q_ref).norm(), 1e-5);
}

TEST(SimulatedRobotRealTime, RefusesLockstepAndASecondStart) {
  const Model model = sv2();
  SimulatedRobotOptions o;
  o.lockstep = true;
  SimulatedRobot lockstep(model, o);
  HandClock clock;
  EXPECT_THROW(lockstep.startRealTime(clock), SetupError);
  RealTimeRobot rt(model);
  EXPECT_THROW(rt.robot->startRealTime(rt.clock), SetupError);
  SimulatedRobotOptions bad;
  bad.realtime_step_s = 0.0;
  EXPECT_THROW(SimulatedRobot(model, bad), SetupError);
}

}  // namespace
}  // namespace softshape::twin
