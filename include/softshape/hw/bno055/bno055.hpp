#pragma once
// BNO055 driver over the data-sheet UART protocol (BST-BNO055-DS000-14 §4.7): setup into a fusion
// mode, calibration status and the per-tick quaternion read with over-run retry and stale
// detection.

#include <Eigen/Geometry>
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>

#include "softshape/core/clock.hpp"
#include "softshape/core/expected.hpp"
#include "softshape/hw/bno055/bno055_protocol.hpp"
#include "softshape/hw/serial/serial_port.hpp"

namespace softshape::hw {

/// Setup parameters of one BNO055.
struct Bno055Config {
  /// Name used in setup messages (e.g. the device path or "imu 1 on /dev/ttyUSB1").
  std::string port_name{"bno055"};
  /// Fusion mode to run: kNdof (absolute) or kImu (relative heading); others are refused at setup.
  bno055::OperatingMode mode{bno055::OperatingMode::kNdof};
  /// Optional AXIS_MAP_CONFIG / AXIS_MAP_SIGN, written in CONFIGMODE and read back.
  std::optional<bno055::AxisRemap> axis_remap{};
  /// Reset the chip with SYS_TRIGGER.RST_SYS before configuring it (waits for CHIP_ID again).
  bool reset_on_setup{false};
  /// CHIP_ID polls before giving up (Adafruit: 1 s at 10 ms).
  int chip_id_attempts{100};
  /// Pause between two CHIP_ID polls (on the injected clock).
  std::chrono::milliseconds chip_id_retry_period{10};
  /// Wait for the whole reply of one command, on the driver's clock.
  std::chrono::milliseconds reply_timeout{10};
  /// After a command got no complete reply (timeout, or a frame that failed to decode), the next
  /// command waits until this long after the deadline, reading and discarding whatever arrives, so
  /// that the late reply is not taken for its answer. It must cover the late-reply window of the
  /// line: the USB latency beyond reply_timeout (FTDI latency timer: 16 ms by default) plus the
  /// chip's turnaround. 0 only flushes the input.
  std::chrono::milliseconds late_reply_guard{20};
  /// Resends of a command answered with EE 07 (bus over-run) or EE 0A (receive timeout); the
  /// kernel driver uses 5.
  int max_retries{5};
  /// Extra wait added to each mode-switch time of data sheet Table 3-6.
  std::chrono::milliseconds mode_switch_margin{1};
};

/// Transaction counters since construction (for the run report).
struct Bno055Counters {
  std::uint64_t transactions{0};   ///< commands sent, retries included
  std::uint64_t retries{0};        ///< resends after EE 07 / EE 0A
  std::uint64_t timeouts{0};       ///< transactions without a complete reply
  std::uint64_t device_errors{0};  ///< final EE status other than WRITE_SUCCESS
  std::uint64_t malformed{0};      ///< replies that failed to decode
  std::uint64_t quaternion_reads{0};
  std::uint64_t stale_reads{0};      ///< quaternion reads that repeated the previous raw sample
  std::uint64_t resets_detected{0};  ///< quaternion reads that found the chip reset
  /// Replies discarded because they cannot answer the pending command (EE 01 to a read, BB to a
  /// write) or arrived while the late-reply guard was waited out; one per frame, or per read of
  /// the port for bytes that do not form one.
  std::uint64_t stale_replies{0};
};

/// Outcome of one quaternion read.
struct QuaternionReading {
  /// kOk: a new sample; kStale: the same raw sample as the previous read (fusion runs at 100 Hz);
  /// kDeviceError: the chip answered EE xx, or reset (see device_reset), or has no output yet;
  /// kTimeout / kMalformed / kClosed / kIoError: the transaction failed.
  IoStatus status{IoStatus::kTimeout};
  /// Unit quaternion of the sensor frame (after the axis remap) in the chip's fusion frame;
  /// the last good value when status != kOk (identity before the first one).
  Eigen::Quaterniond orientation{Eigen::Quaterniond::Identity()};
  /// True when `orientation` is not a new sample.
  bool stale{true};
  /// True when the chip was found in CONFIGMODE with zero outputs (it reset): run setup() again.
  bool device_reset{false};
};

/// One BNO055 on one serial line (115200 8N1). Not thread-safe; the port and clock must outlive it.
///
/// setup() may allocate (messages); every other call is noexcept and allocation-free. Device delays
/// (mode switches, CHIP_ID polling), reply deadlines and the late-reply guard are on the injected
/// clock (the port's timeouts should run on the same clock).
///
/// The UART protocol carries no request identifier: a read is answered by `BB len data` with len
/// equal to the length asked (anything else is kMalformed), a write by `EE 01`. A reply that cannot
/// answer the command (EE 01 to a read, BB to a write) is discarded as stale; after a command went
/// unanswered the next one first waits out Bno055Config::late_reply_guard.
class Bno055 {
 public:
  Bno055(SerialPort& port, Clock& clock, Bno055Config config);

  /// Waits for CHIP_ID 0xA0, enters CONFIGMODE, selects page 0, writes the optional axis remap and
  /// switches to the fusion mode, waiting the Table 3-6 times. The error names the port, the
  /// register and the value found versus the value expected.
  [[nodiscard]] Status setup();

  /// True after a successful setup() and until a reset is detected.
  [[nodiscard]] bool isReady() const noexcept { return ready_; }

  /// Reads QUA_DATA (0x20..0x27) and normalises it. Compares the raw bytes with the previous
  /// sample to report kStale.
  [[nodiscard]] QuaternionReading readQuaternion() noexcept;

  /// Reads CALIB_STAT.
  [[nodiscard]] IoStatus readCalibration(bno055::CalibrationStatus& status) noexcept;

  /// Reads OPR_MODE.
  [[nodiscard]] IoStatus readOperatingMode(bno055::OperatingMode& mode) noexcept;

  /// Raw register read of `out.size()` (1..128) bytes from `reg` on the current page, with retries.
  [[nodiscard]] IoStatus readRegisters(std::uint8_t reg, std::span<std::uint8_t> out) noexcept;

  /// Raw register write of 1..128 bytes, with retries; kOk only on EE 01.
  [[nodiscard]] IoStatus writeRegisters(std::uint8_t reg,
                                        std::span<const std::uint8_t> data) noexcept;

  /// Writes SYS_TRIGGER.RST_SYS (no reply is expected); the chip is not ready afterwards.
  [[nodiscard]] IoStatus requestReset() noexcept;

  /// Counters since construction.
  [[nodiscard]] const Bno055Counters& counters() const noexcept { return counters_; }
  /// Status byte of the last EE reply other than WRITE_SUCCESS (empty if none yet).
  [[nodiscard]] std::optional<bno055::ResponseStatus> lastDeviceStatus() const noexcept {
    return last_device_status_;
  }
  /// Last decode error (kNone if none yet).
  [[nodiscard]] bno055::DecodeError lastDecodeError() const noexcept { return last_decode_error_; }
  /// The configuration given at construction.
  [[nodiscard]] const Bno055Config& config() const noexcept { return config_; }

 private:
  enum class Expect : std::uint8_t { kRead, kWrite };
  IoStatus transact(const bno055::CommandFrame& command,
                    Expect expect,
                    std::span<std::uint8_t> out) noexcept;
  IoStatus transactOnce(const bno055::CommandFrame& command,
                        Expect expect,
                        std::span<std::uint8_t> out,
                        bool& retry) noexcept;
  Status waitForChipId();
  Status writeChecked(bno055::Register reg, std::uint8_t value, const char* what);
  void sleepFor(std::chrono::nanoseconds d) noexcept;
  /// Waits out a pending late-reply guard (reading and discarding input), then flushes the input.
  void settleLine() noexcept;

  SerialPort& port_;
  Clock& clock_;
  Bno055Config config_;
  Bno055Counters counters_{};
  std::array<std::uint8_t, bno055::kMaxReplySize> rx_{};
  std::array<std::uint8_t, bno055::kQuaternionSize> last_raw_{};
  bool have_last_raw_{false};
  Eigen::Quaterniond last_orientation_{Eigen::Quaterniond::Identity()};
  std::optional<bno055::ResponseStatus> last_device_status_{};
  bno055::DecodeError last_decode_error_{bno055::DecodeError::kNone};
  bno055::OperatingMode current_mode_{bno055::OperatingMode::kConfig};
  bool ready_{false};
  Clock::TimePoint guard_until_{};
  bool guard_pending_{false};
};

}  // namespace softshape::hw
