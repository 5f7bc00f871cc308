#include "softshape/hw/bno055/bno055_protocol.hpp"

#include <algorithm>
#include <cmath>

namespace softshape::hw::bno055 {

const char* toString(ResponseStatus status) noexcept {
  switch (status) {
    case ResponseStatus::kWriteSuccess:
      return "WRITE_SUCCESS";
    case ResponseStatus::kReadFail:
      return "READ_FAIL";
    case ResponseStatus::kWriteFail:
      return "WRITE_FAIL";
    case ResponseStatus::kRegmapInvalidAddress:
      return "REGMAP_INVALID_ADDRESS";
    case ResponseStatus::kRegmapWriteDisabled:
      return "REGMAP_WRITE_DISABLED";
    case ResponseStatus::kWrongStartByte:
      return "WRONG_START_BYTE";
    case ResponseStatus::kBusOverRunError:
      return "BUS_OVER_RUN_ERROR";
    case ResponseStatus::kMaxLengthError:
      return "MAX_LENGTH_ERROR";
    case ResponseStatus::kMinLengthError:
      return "MIN_LENGTH_ERROR";
    case ResponseStatus::kReceiveCharacterTimeout:
      return "RECEIVE_CHARACTER_TIMEOUT";
  }
  return "UNKNOWN";
}

const char* toString(OperatingMode mode) noexcept {
  switch (mode) {
    case OperatingMode::kConfig:
      return "CONFIGMODE";
    case OperatingMode::kAccOnly:
      return "ACCONLY";
    case OperatingMode::kMagOnly:
      return "MAGONLY";
    case OperatingMode::kGyroOnly:
      return "GYROONLY";
    case OperatingMode::kAccMag:
      return "ACCMAG";
    case OperatingMode::kAccGyro:
      return "ACCGYRO";
    case OperatingMode::kMagGyro:
      return "MAGGYRO";
    case OperatingMode::kAmg:
      return "AMG";
    case OperatingMode::kImu:
      return "IMU";
    case OperatingMode::kCompass:
      return "COMPASS";
    case OperatingMode::kM4g:
      return "M4G";
    case OperatingMode::kNdofFmcOff:
      return "NDOF_FMC_OFF";
    case OperatingMode::kNdof:
      return "NDOF";
  }
  return "UNKNOWN";
}

const char* toString(DecodeError error) noexcept {
  switch (error) {
    case DecodeError::kNone:
      return "none";
    case DecodeError::kBadStartByte:
      return "bad start byte";
    case DecodeError::kUnknownStatusCode:
      return "unknown status code";
    case DecodeError::kZeroLength:
      return "zero length";
    case DecodeError::kLengthMismatch:
      return "length mismatch";
    case DecodeError::kUnexpectedData:
      return "data reply to a write";
  }
  return "unknown";
}

std::chrono::nanoseconds fusionPeriod(OperatingMode mode) noexcept {
  using std::chrono::milliseconds;
  switch (mode) {
    case OperatingMode::kImu:
    case OperatingMode::kNdof:
    case OperatingMode::kNdofFmcOff:
      return milliseconds(10);
    case OperatingMode::kCompass:
      return milliseconds(50);
    case OperatingMode::kM4g:
      return milliseconds(20);
    default:
      return std::chrono::nanoseconds(0);
  }
}

std::chrono::milliseconds modeSwitchTime(OperatingMode from, OperatingMode to) noexcept {
  if (from == to) return std::chrono::milliseconds(0);
  if (to == OperatingMode::kConfig) return std::chrono::milliseconds(19);
  return std::chrono::milliseconds(7);
}

CalibrationStatus decodeCalibrationStatus(std::uint8_t calib_stat) noexcept {
  CalibrationStatus s;
  s.system = static_cast<std::uint8_t>((calib_stat >> 6) & 0x03);
  s.gyroscope = static_cast<std::uint8_t>((calib_stat >> 4) & 0x03);
  s.accelerometer = static_cast<std::uint8_t>((calib_stat >> 2) & 0x03);
  s.magnetometer = static_cast<std::uint8_t>(calib_stat & 0x03);
  return s;
}

std::uint8_t encodeCalibrationStatus(const CalibrationStatus& status) noexcept {
  const auto clamp3 = [](std::uint8_t v) { return static_cast<unsigned>(std::min<int>(v, 3)); };
  return static_cast<std::uint8_t>(
      (clamp3(status.system) << 6U) | (clamp3(status.gyroscope) << 4U) |
      (clamp3(status.accelerometer) << 2U) | clamp3(status.magnetometer));
}

namespace {
std::int16_t readInt16Le(const std::uint8_t* p) noexcept {
  const auto u = static_cast<std::uint16_t>(p[0] | (p[1] << 8));
  return static_cast<std::int16_t>(u);
}
void writeInt16Le(std::int16_t v, std::uint8_t* p) noexcept {
  const auto u = static_cast<std::uint16_t>(v);
  p[0] = static_cast<std::uint8_t>(u & 0xFFU);
  p[1] = static_cast<std::uint8_t>(u >> 8U);
}
std::int16_t toLsb(double component) noexcept {
  const double scaled = std::round(component * kQuaternionLsbPerUnit);
  if (!(scaled == scaled)) return 0;  // NaN
  return static_cast<std::int16_t>(std::clamp(scaled, -32768.0, 32767.0));
}
}  // namespace

RawQuaternion decodeRawQuaternion(std::span<const std::uint8_t, 8> bytes) noexcept {
  RawQuaternion r;
  r.w_lsb = readInt16Le(&bytes[0]);
  r.x_lsb = readInt16Le(&bytes[2]);
  r.y_lsb = readInt16Le(&bytes[4]);
  r.z_lsb = readInt16Le(&bytes[6]);
  return r;
}

void encodeRawQuaternion(const RawQuaternion& raw, std::span<std::uint8_t, 8> bytes) noexcept {
  writeInt16Le(raw.w_lsb, &bytes[0]);
  writeInt16Le(raw.x_lsb, &bytes[2]);
  writeInt16Le(raw.y_lsb, &bytes[4]);
  writeInt16Le(raw.z_lsb, &bytes[6]);
}

Eigen::Quaterniond toQuaternion(const RawQuaternion& raw) noexcept {
  return {raw.w_lsb / kQuaternionLsbPerUnit,
          raw.x_lsb / kQuaternionLsbPerUnit,
          raw.y_lsb / kQuaternionLsbPerUnit,
          raw.z_lsb / kQuaternionLsbPerUnit};
}

RawQuaternion fromQuaternion(const Eigen::Quaterniond& q) noexcept {
  return {toLsb(q.w()), toLsb(q.x()), toLsb(q.y()), toLsb(q.z())};
}

CommandFrame encodeWriteCommand(std::uint8_t reg, std::span<const std::uint8_t> data) noexcept {
  CommandFrame frame;
  if (data.empty() || data.size() > kMaxPayload) return frame;
  frame.bytes[0] = kStartByte;
  frame.bytes[1] = kWriteCommand;
  frame.bytes[2] = reg;
  frame.bytes[3] = static_cast<std::uint8_t>(data.size());
  std::copy(data.begin(), data.end(), frame.bytes.begin() + 4);
  frame.size = 4 + data.size();
  return frame;
}

CommandFrame encodeReadCommand(std::uint8_t reg, std::size_t length) noexcept {
  CommandFrame frame;
  if (length == 0 || length > kMaxPayload) return frame;
  frame.bytes[0] = kStartByte;
  frame.bytes[1] = kReadCommand;
  frame.bytes[2] = reg;
  frame.bytes[3] = static_cast<std::uint8_t>(length);
  frame.size = 4;
  return frame;
}

namespace {
Reply invalid(DecodeError e) noexcept {
  Reply r;
  r.kind = ReplyKind::kInvalid;
  r.error = e;
  return r;
}

Reply decodeStatus(std::span<const std::uint8_t> bytes) noexcept {
  Reply r;
  r.expected_size = 2;
  if (bytes.size() < 2) return r;  // incomplete
  if (!isKnownStatus(bytes[1])) return invalid(DecodeError::kUnknownStatusCode);
  r.kind = ReplyKind::kStatus;
  r.status = static_cast<ResponseStatus>(bytes[1]);
  r.frame_size = 2;
  return r;
}
}  // namespace

Reply decodeReadReply(std::span<const std::uint8_t> bytes, std::size_t requested_length) noexcept {
  if (bytes.empty()) return {};
  if (bytes[0] == kStatusResponse) return decodeStatus(bytes);
  if (bytes[0] != kReadResponse) return invalid(DecodeError::kBadStartByte);
  if (bytes.size() < 2) return {};
  const std::size_t len = bytes[1];
  if (len == 0) return invalid(DecodeError::kZeroLength);
  if (len != requested_length) return invalid(DecodeError::kLengthMismatch);
  Reply r;
  r.expected_size = 2 + len;
  if (bytes.size() < r.expected_size) return r;
  r.kind = ReplyKind::kData;
  r.frame_size = r.expected_size;
  r.data = bytes.subspan(2, len);
  return r;
}

Reply decodeWriteReply(std::span<const std::uint8_t> bytes) noexcept {
  if (bytes.empty()) return {};
  if (bytes[0] == kStatusResponse) return decodeStatus(bytes);
  if (bytes[0] == kReadResponse) return invalid(DecodeError::kUnexpectedData);
  return invalid(DecodeError::kBadStartByte);
}

bool isValidAxisRemap(const AxisRemap& remap) noexcept {
  if ((remap.config & 0xC0U) != 0) return false;
  unsigned seen = 0;
  for (unsigned i = 0; i < 3; ++i) {
    const unsigned axis = (remap.config >> (2 * i)) & 0x03U;
    if (axis > 2) return false;
    seen |= 1U << axis;
  }
  return seen == 0x07U && (remap.sign & 0xF8U) == 0;
}

Eigen::Matrix3d axisRemapMatrix(const AxisRemap& remap) noexcept {
  Eigen::Matrix3d m = Eigen::Matrix3d::Zero();
  if (!isValidAxisRemap(remap)) return Eigen::Matrix3d::Identity();
  for (unsigned i = 0; i < 3; ++i) {
    const unsigned axis = (remap.config >> (2 * i)) & 0x03U;
    const bool negative = ((remap.sign >> (2 - i)) & 0x01U) != 0;
    m(static_cast<Eigen::Index>(axis), static_cast<Eigen::Index>(i)) = negative ? -1.0 : 1.0;
  }
  return m;
}

}  // namespace softshape::hw::bno055
