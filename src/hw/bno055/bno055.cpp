#include "softshape/hw/bno055/bno055.hpp"

#include <algorithm>
#include <cstdio>
#include <utility>

namespace softshape::hw {

using bno055::address;
using bno055::OperatingMode;
using bno055::Register;
using bno055::ReplyKind;
using bno055::ResponseStatus;

namespace {

/// OPR_MODE bits 7:4 are reserved; the mode is bits 3:0.
constexpr std::uint8_t kOprModeMask = 0x0F;

std::string hex(unsigned value) {
  char buf[8];
  std::snprintf(buf, sizeof(buf), "0x%02X", value);
  return buf;
}

const char* registerName(Register reg) {
  switch (reg) {
    case Register::kChipId:
      return "CHIP_ID";
    case Register::kPageId:
      return "PAGE_ID";
    case Register::kQuaData:
      return "QUA_DATA";
    case Register::kCalibStat:
      return "CALIB_STAT";
    case Register::kOprMode:
      return "OPR_MODE";
    case Register::kSysTrigger:
      return "SYS_TRIGGER";
    case Register::kAxisMapConfig:
      return "AXIS_MAP_CONFIG";
    case Register::kAxisMapSign:
      return "AXIS_MAP_SIGN";
    default:
      return "register";
  }
}

std::string regLabel(Register reg) {
  return std::string(registerName(reg)) + " (" + hex(address(reg)) + ")";
}

}  // namespace

Bno055::Bno055(SerialPort& port, Clock& clock, Bno055Config config)
    : port_(port), clock_(clock), config_(std::move(config)) {}

void Bno055::sleepFor(std::chrono::nanoseconds d) noexcept {
  if (d.count() > 0) clock_.sleepUntil(clock_.now() + d);
}

void Bno055::settleLine() noexcept {
  if (guard_pending_) {
    guard_pending_ = false;
    for (;;) {
      const Clock::TimePoint now = clock_.now();
      if (now >= guard_until_) break;
      std::size_t n = 0;
      if (port_.read(rx_, guard_until_ - now, n) != IoStatus::kOk) break;  // quiet until the end
      if (n > 0) ++counters_.stale_replies;
    }
  }
  port_.flushInput();
}

IoStatus Bno055::transactOnce(const bno055::CommandFrame& command,
                              Expect expect,
                              std::span<std::uint8_t> out,
                              bool& retry) noexcept {
  retry = false;
  settleLine();
  ++counters_.transactions;
  const IoStatus ws = port_.write(command.view());
  if (ws != IoStatus::kOk) return ws;

  const Clock::TimePoint deadline = clock_.now() + config_.reply_timeout;
  std::size_t have = 0;
  const auto unanswered = [this](IoStatus s) {
    guard_until_ = clock_.now() + config_.late_reply_guard;
    guard_pending_ = true;
    return s;
  };
  for (;;) {
    const std::span<const std::uint8_t> got(rx_.data(), have);
    const bno055::Reply reply = expect == Expect::kRead ? bno055::decodeReadReply(got, out.size())
                                                        : bno055::decodeWriteReply(got);
    // A reply that cannot answer this command is the late answer to an earlier one: drop it.
    std::size_t stale_frame = 0;
    if (expect == Expect::kRead && reply.kind == ReplyKind::kStatus &&
        reply.status == ResponseStatus::kWriteSuccess) {
      stale_frame = 2;
    } else if (expect == Expect::kWrite && reply.kind == ReplyKind::kInvalid &&
               reply.error == bno055::DecodeError::kUnexpectedData &&
               (have < 2 || (rx_[1] > 0 && rx_[1] <= bno055::kMaxPayload))) {
      stale_frame = have < 2 ? 2 : 2 + std::size_t{rx_[1]};  // BB len data: a read's reply
    }
    if (stale_frame > 0 && have >= stale_frame && have >= 2) {
      ++counters_.stale_replies;
      std::copy(rx_.begin() + static_cast<std::ptrdiff_t>(stale_frame),
                rx_.begin() + static_cast<std::ptrdiff_t>(have),
                rx_.begin());
      have -= stale_frame;
      continue;
    }
    if (stale_frame == 0) {
      switch (reply.kind) {
        case ReplyKind::kData:
          std::copy(reply.data.begin(), reply.data.end(), out.begin());
          return IoStatus::kOk;
        case ReplyKind::kStatus:
          if (expect == Expect::kWrite && reply.status == ResponseStatus::kWriteSuccess) {
            return IoStatus::kOk;
          }
          last_device_status_ = reply.status;
          retry = reply.status == ResponseStatus::kBusOverRunError ||
                  reply.status == ResponseStatus::kReceiveCharacterTimeout;
          return IoStatus::kDeviceError;
        case ReplyKind::kInvalid:
          last_decode_error_ = reply.error;
          return unanswered(IoStatus::kMalformed);
        case ReplyKind::kIncomplete:
          break;
      }
    }
    // Ask for exactly the rest of the frame, so that nothing after it is consumed.
    std::size_t want = 1;
    if (stale_frame > have) {
      want = stale_frame - have;
    } else if (reply.expected_size > have) {
      want = reply.expected_size - have;
    } else if (have < 2) {
      want = 2 - have;
    }
    want = std::min(want, rx_.size() - have);
    const Clock::TimePoint now = clock_.now();
    if (now >= deadline) return unanswered(IoStatus::kTimeout);
    std::size_t n = 0;
    const IoStatus rs = port_.read(std::span(rx_.data() + have, want), deadline - now, n);
    if (rs == IoStatus::kTimeout) return unanswered(IoStatus::kTimeout);
    if (rs != IoStatus::kOk) return rs;
    have += n;
  }
}

IoStatus Bno055::transact(const bno055::CommandFrame& command,
                          Expect expect,
                          std::span<std::uint8_t> out) noexcept {
  if (command.size == 0) return IoStatus::kMalformed;
  for (int attempt = 0;; ++attempt) {
    bool retry = false;
    const IoStatus s = transactOnce(command, expect, out, retry);
    if (retry && attempt < config_.max_retries) {
      ++counters_.retries;
      continue;
    }
    switch (s) {
      case IoStatus::kTimeout:
        ++counters_.timeouts;
        break;
      case IoStatus::kDeviceError:
        ++counters_.device_errors;
        break;
      case IoStatus::kMalformed:
        ++counters_.malformed;
        break;
      default:
        break;
    }
    return s;
  }
}

IoStatus Bno055::readRegisters(std::uint8_t reg, std::span<std::uint8_t> out) noexcept {
  return transact(bno055::encodeReadCommand(reg, out.size()), Expect::kRead, out);
}

IoStatus Bno055::writeRegisters(std::uint8_t reg, std::span<const std::uint8_t> data) noexcept {
  return transact(bno055::encodeWriteCommand(reg, data), Expect::kWrite, {});
}

IoStatus Bno055::requestReset() noexcept {
  const std::array<std::uint8_t, 1> value{bno055::kSysTriggerResetBit};
  const auto frame = bno055::encodeWriteCommand(address(Register::kSysTrigger), value);
  port_.flushInput();
  ++counters_.transactions;
  ready_ = false;
  have_last_raw_ = false;
  current_mode_ = OperatingMode::kConfig;
  return port_.write(frame.view());
}

IoStatus Bno055::readCalibration(bno055::CalibrationStatus& status) noexcept {
  std::array<std::uint8_t, 1> b{};
  const IoStatus s = readRegisters(address(Register::kCalibStat), b);
  if (s == IoStatus::kOk) status = bno055::decodeCalibrationStatus(b[0]);
  return s;
}

IoStatus Bno055::readOperatingMode(OperatingMode& mode) noexcept {
  std::array<std::uint8_t, 1> b{};
  const IoStatus s = readRegisters(address(Register::kOprMode), b);
  if (s == IoStatus::kOk) mode = static_cast<OperatingMode>(b[0] & kOprModeMask);
  return s;
}

QuaternionReading Bno055::readQuaternion() noexcept {
  QuaternionReading r;
  r.orientation = last_orientation_;
  ++counters_.quaternion_reads;
  std::array<std::uint8_t, bno055::kQuaternionSize> raw{};
  r.status = readRegisters(address(Register::kQuaData), raw);
  if (r.status != IoStatus::kOk) return r;

  if (std::all_of(raw.begin(), raw.end(), [](std::uint8_t b) { return b == 0; })) {
    // A fused quaternion has unit norm: all zeros means the outputs were cleared. Ask the mode
    // to tell a reset (CONFIGMODE) from a fusion that has not produced its first sample yet.
    OperatingMode mode = OperatingMode::kConfig;
    if (readOperatingMode(mode) == IoStatus::kOk && mode == OperatingMode::kConfig) {
      r.device_reset = true;
      ready_ = false;
      have_last_raw_ = false;
      current_mode_ = OperatingMode::kConfig;
      ++counters_.resets_detected;
    }
    r.status = IoStatus::kDeviceError;
    return r;
  }
  if (have_last_raw_ && raw == last_raw_) {
    ++counters_.stale_reads;
    r.status = IoStatus::kStale;
    return r;
  }
  Eigen::Quaterniond q = bno055::toQuaternion(
      bno055::decodeRawQuaternion(std::span<const std::uint8_t, bno055::kQuaternionSize>(raw)));
  const double norm = q.norm();
  if (!(norm > 0.5 && norm < 1.5)) {
    ++counters_.malformed;
    r.status = IoStatus::kMalformed;
    return r;
  }
  q.coeffs() /= norm;
  last_raw_ = raw;
  have_last_raw_ = true;
  last_orientation_ = q;
  r.orientation = q;
  r.stale = false;
  r.status = IoStatus::kOk;
  return r;
}

// ---- setup ---------------------------------------------------------------------------------

Status Bno055::waitForChipId() {
  std::array<std::uint8_t, 1> id{};
  IoStatus last = IoStatus::kTimeout;
  const int attempts = std::max(config_.chip_id_attempts, 1);
  for (int i = 0; i < attempts; ++i) {
    if (i > 0) sleepFor(config_.chip_id_retry_period);
    last = readRegisters(address(Register::kChipId), id);
    if (last == IoStatus::kOk) {
      if (id[0] == bno055::kChipIdValue) return Status::ok();
      return Error{"BNO055 on " + config_.port_name + ": " + regLabel(Register::kChipId) +
                   " reads " + hex(id[0]) + ", expected " + hex(bno055::kChipIdValue) +
                   " (is this a BNO055?)"};
    }
  }
  std::string msg = "BNO055 on " + config_.port_name + ": no valid reply to the read of " +
                    regLabel(Register::kChipId) + " after " + std::to_string(attempts) +
                    " attempts (last outcome: " + toString(last);
  if (last == IoStatus::kTimeout) {
    msg += ", " + std::to_string(config_.reply_timeout.count()) +
           " ms each; check power, wiring, PS1 = 1 for UART and 115200 baud";
  } else if (last == IoStatus::kDeviceError && last_device_status_) {
    msg += std::string(", status EE ") + hex(static_cast<unsigned>(*last_device_status_)) + " " +
           bno055::toString(*last_device_status_);
  } else if (last == IoStatus::kMalformed) {
    msg += std::string(", ") + bno055::toString(last_decode_error_);
  }
  return Error{msg + ")"};
}

Status Bno055::writeChecked(Register reg, std::uint8_t value, const char* what) {
  const std::array<std::uint8_t, 1> data{value};
  const IoStatus s = writeRegisters(address(reg), data);
  if (s == IoStatus::kOk) return Status::ok();
  std::string msg = "BNO055 on " + config_.port_name + ": write of " + hex(value) + " (" + what +
                    ") to " + regLabel(reg) + " failed: " + toString(s);
  if (s == IoStatus::kDeviceError && last_device_status_) {
    msg += std::string(", status EE ") + hex(static_cast<unsigned>(*last_device_status_)) + " " +
           bno055::toString(*last_device_status_);
  }
  return Error{msg};
}

Status Bno055::setup() {
  ready_ = false;
  have_last_raw_ = false;
  const std::string who = "BNO055 on " + config_.port_name + ": ";
  if (config_.mode != OperatingMode::kNdof && config_.mode != OperatingMode::kImu) {
    return Error{who + "mode " + bno055::toString(config_.mode) + " (" +
                 hex(static_cast<unsigned>(config_.mode)) +
                 ") is not supported, expected NDOF (0x0C) or IMU (0x08)"};
  }
  if (config_.axis_remap && !bno055::isValidAxisRemap(*config_.axis_remap)) {
    return Error{who + "axis remap config " + hex(config_.axis_remap->config) + " / sign " +
                 hex(config_.axis_remap->sign) +
                 " is invalid, expected a permutation of X, Y, Z (2 bits each) and sign bits 2:0"};
  }
  if (Status s = waitForChipId(); !s) return s;
  if (config_.reset_on_setup) {
    if (const IoStatus s = requestReset(); s != IoStatus::kOk) {
      return Error{who + "write of RST_SYS to " + regLabel(Register::kSysTrigger) +
                   " failed: " + toString(s)};
    }
    sleepFor(config_.chip_id_retry_period);
    if (Status s = waitForChipId(); !s) return Error{s.message() + " (after RST_SYS reset)"};
  }
  if (Status s = writeChecked(Register::kPageId, 0, "page 0"); !s) return s;

  OperatingMode mode = OperatingMode::kConfig;
  if (const IoStatus s = readOperatingMode(mode); s != IoStatus::kOk) {
    return Error{who + "read of " + regLabel(Register::kOprMode) + " failed: " + toString(s)};
  }
  if (mode != OperatingMode::kConfig) {
    if (Status s = writeChecked(Register::kOprMode, 0x00, "CONFIGMODE"); !s) return s;
    sleepFor(bno055::modeSwitchTime(mode, OperatingMode::kConfig) + config_.mode_switch_margin);
  }
  current_mode_ = OperatingMode::kConfig;

  if (config_.axis_remap) {
    const bno055::AxisRemap& remap = *config_.axis_remap;
    if (Status s = writeChecked(Register::kAxisMapConfig, remap.config, "axis map"); !s) return s;
    if (Status s = writeChecked(Register::kAxisMapSign, remap.sign, "axis signs"); !s) return s;
    std::array<std::uint8_t, 2> back{};
    if (const IoStatus s = readRegisters(address(Register::kAxisMapConfig), back);
        s != IoStatus::kOk) {
      return Error{who + "read-back of " + regLabel(Register::kAxisMapConfig) +
                   " failed: " + toString(s)};
    }
    if (back[0] != remap.config || back[1] != remap.sign) {
      return Error{who + regLabel(Register::kAxisMapConfig) + " / " +
                   regLabel(Register::kAxisMapSign) + " read " + hex(back[0]) + " / " +
                   hex(back[1]) + ", expected " + hex(remap.config) + " / " + hex(remap.sign)};
    }
  }

  const auto target = static_cast<std::uint8_t>(config_.mode);
  if (Status s = writeChecked(Register::kOprMode, target, bno055::toString(config_.mode)); !s) {
    return s;
  }
  sleepFor(bno055::modeSwitchTime(OperatingMode::kConfig, config_.mode) +
           config_.mode_switch_margin);
  if (const IoStatus s = readOperatingMode(mode); s != IoStatus::kOk) {
    return Error{who + "read-back of " + regLabel(Register::kOprMode) + " failed: " + toString(s)};
  }
  if (mode != config_.mode) {
    return Error{who + regLabel(Register::kOprMode) + " reads " + hex(static_cast<unsigned>(mode)) +
                 " (" + bno055::toString(mode) + "), expected " + hex(target) + " (" +
                 bno055::toString(config_.mode) + ")"};
  }
  current_mode_ = config_.mode;
  ready_ = true;
  return Status::ok();
}

}  // namespace softshape::hw
