#pragma once
// BNO055 UART protocol codec (data sheet BST-BNO055-DS000-14 §4.7).
// Pure functions over fixed buffers: no allocation, no I/O, no exceptions.
//
//   write:  AA 00 <reg> <len> <data x len>   ->  EE <status>          (EE 01 = success)
//   read:   AA 01 <reg> <len>                ->  BB <len> <data x len>  or  EE <status>

#include <Eigen/Geometry>
#include <array>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>

namespace softshape::hw::bno055 {

/// Line settings of the BNO055 UART: 115200 bit/s, 8N1, no flow control.
inline constexpr std::uint32_t kBaudRate = 115200;
/// First byte of every command.
inline constexpr std::uint8_t kStartByte = 0xAA;
/// Second byte of a write command.
inline constexpr std::uint8_t kWriteCommand = 0x00;
/// Second byte of a read command.
inline constexpr std::uint8_t kReadCommand = 0x01;
/// First byte of a successful read reply.
inline constexpr std::uint8_t kReadResponse = 0xBB;
/// First byte of a status reply.
inline constexpr std::uint8_t kStatusResponse = 0xEE;
/// Largest payload of one read or write [bytes].
inline constexpr std::size_t kMaxPayload = 128;
/// Largest command on the wire: 4 header bytes + payload.
inline constexpr std::size_t kMaxCommandSize = 4 + kMaxPayload;
/// Largest reply on the wire: BB len + payload.
inline constexpr std::size_t kMaxReplySize = 2 + kMaxPayload;
/// Number of registers of one page.
inline constexpr std::size_t kPageSize = 0x80;
/// Receiver reset after this gap between two bytes of one command (kernel driver observation).
inline constexpr std::chrono::milliseconds kInterByteTimeout{30};

/// Status byte of an `EE xx` reply (data sheet Table 4-8).
enum class ResponseStatus : std::uint8_t {
  kWriteSuccess = 0x01,
  kReadFail = 0x02,
  kWriteFail = 0x03,
  kRegmapInvalidAddress = 0x04,
  kRegmapWriteDisabled = 0x05,
  kWrongStartByte = 0x06,
  kBusOverRunError = 0x07,
  kMaxLengthError = 0x08,
  kMinLengthError = 0x09,
  kReceiveCharacterTimeout = 0x0A,
};

/// True for the status codes 0x01..0x0A defined by the data sheet.
[[nodiscard]] constexpr bool isKnownStatus(std::uint8_t code) noexcept {
  return code >= 0x01 && code <= 0x0A;
}

/// Data-sheet name of a status (static string; "UNKNOWN" for undefined codes).
const char* toString(ResponseStatus status) noexcept;

/// Page-0 registers (data sheet §4.3; the multi-byte blocks name their first, least significant
/// byte).
enum class Register : std::uint8_t {
  kChipId = 0x00,      ///< reads 0xA0
  kAccId = 0x01,       ///< reads 0xFB
  kMagId = 0x02,       ///< reads 0x32
  kGyrId = 0x03,       ///< reads 0x0F
  kSwRevIdLsb = 0x04,  ///< firmware revision, LSB
  kSwRevIdMsb = 0x05,  ///< firmware revision, MSB
  kBlRevId = 0x06,     ///< boot loader revision
  kPageId = 0x07,      ///< 0 selects page 0
  kAccData = 0x08,     ///< x, y, z int16 LE; 1 m/s^2 = 100 LSB
  kMagData = 0x0E,     ///< x, y, z int16 LE; 1 uT = 16 LSB
  kGyrData = 0x14,     ///< x, y, z int16 LE; 1 dps = 16 LSB
  kEulData = 0x1A,     ///< heading, roll, pitch int16 LE; 1 deg = 16 LSB
  kQuaData = 0x20,     ///< w, x, y, z int16 LE; 1.0 = 2^14 LSB (0x20..0x27)
  kLiaData = 0x28,     ///< linear acceleration x, y, z; 1 m/s^2 = 100 LSB
  kGrvData = 0x2E,     ///< gravity x, y, z; 1 m/s^2 = 100 LSB
  kTemp = 0x34,        ///< temperature [deg C], int8
  kCalibStat = 0x35,   ///< SYS 7:6, GYR 5:4, ACC 3:2, MAG 1:0 (0 = uncalibrated .. 3 = calibrated)
  kStResult = 0x36,    ///< self-test bits 0..3 ACC, MAG, GYR, MCU; 0x0F = all pass
  kIntSta = 0x37,
  kSysClkStatus = 0x38,
  kSysStatus = 0x39,  ///< 0 idle, 1 error, ..., 5 fusion running, 6 running without fusion
  kSysErr = 0x3A,
  kUnitSel = 0x3B,
  kOprMode = 0x3D,     ///< OperatingMode
  kPwrMode = 0x3E,     ///< 0 normal, 1 low power, 2 suspend
  kSysTrigger = 0x3F,  ///< bit 5 RST_SYS, bit 7 EXT_CLK_SEL
  kTempSource = 0x40,
  kAxisMapConfig = 0x41,  ///< default 0x24
  kAxisMapSign = 0x42,    ///< default 0x00
  kAccOffset = 0x55,      ///< start of the 22 calibration bytes 0x55..0x6A (CONFIGMODE only)
  kMagRadiusMsb = 0x6A,   ///< last calibration byte
};

/// Register address as a byte.
[[nodiscard]] constexpr std::uint8_t address(Register reg) noexcept {
  return static_cast<std::uint8_t>(reg);
}

/// Expected CHIP_ID.
inline constexpr std::uint8_t kChipIdValue = 0xA0;
/// SYS_TRIGGER bit 5: system reset (the chip resets and sends no reply).
inline constexpr std::uint8_t kSysTriggerResetBit = 0x20;
/// SYS_TRIGGER bit 7: use the external crystal.
inline constexpr std::uint8_t kSysTriggerExtClockBit = 0x80;
/// Reset value of AXIS_MAP_CONFIG (x->x, y->y, z->z).
inline constexpr std::uint8_t kDefaultAxisMapConfig = 0x24;
/// Reset value of AXIS_MAP_SIGN (no sign flips).
inline constexpr std::uint8_t kDefaultAxisMapSign = 0x00;
/// Quaternion scale: 1.0 = 2^14 LSB (data sheet Table 3-31).
inline constexpr double kQuaternionLsbPerUnit = 16384.0;
/// Size of the quaternion block 0x20..0x27 [bytes].
inline constexpr std::size_t kQuaternionSize = 8;

/// OPR_MODE values (data sheet Table 3-5).
enum class OperatingMode : std::uint8_t {
  kConfig = 0x00,
  kAccOnly = 0x01,
  kMagOnly = 0x02,
  kGyroOnly = 0x03,
  kAccMag = 0x04,
  kAccGyro = 0x05,
  kMagGyro = 0x06,
  kAmg = 0x07,
  kImu = 0x08,  ///< accel + gyro fusion, relative heading, 100 Hz
  kCompass = 0x09,
  kM4g = 0x0A,
  kNdofFmcOff = 0x0B,
  kNdof = 0x0C,  ///< 9-DOF absolute orientation, 100 Hz
};

/// Data-sheet name of a mode (static string; "UNKNOWN" for values above 0x0C).
const char* toString(OperatingMode mode) noexcept;

/// True for the fusion modes (IMU, COMPASS, M4G, NDOF_FMC_OFF, NDOF).
[[nodiscard]] constexpr bool isFusionMode(OperatingMode mode) noexcept {
  return static_cast<std::uint8_t>(mode) >= 0x08 && static_cast<std::uint8_t>(mode) <= 0x0C;
}

/// Period of the fused output of a mode (data sheet Table 3-14): 10 ms for IMU/NDOF/NDOF_FMC_OFF,
/// 50 ms for COMPASS, 20 ms for M4G; zero for non-fusion modes.
[[nodiscard]] std::chrono::nanoseconds fusionPeriod(OperatingMode mode) noexcept;

/// Mode-switch time (data sheet Table 3-6): CONFIGMODE -> any: 7 ms; any -> CONFIGMODE: 19 ms;
/// zero when the mode does not change.
[[nodiscard]] std::chrono::milliseconds modeSwitchTime(OperatingMode from,
                                                       OperatingMode to) noexcept;

/// Calibration levels from CALIB_STAT, each 0 (uncalibrated) .. 3 (fully calibrated).
struct CalibrationStatus {
  std::uint8_t system{0};
  std::uint8_t gyroscope{0};
  std::uint8_t accelerometer{0};
  std::uint8_t magnetometer{0};
  friend bool operator==(const CalibrationStatus&, const CalibrationStatus&) = default;
};

/// Splits a CALIB_STAT byte into its four 2-bit fields.
[[nodiscard]] CalibrationStatus decodeCalibrationStatus(std::uint8_t calib_stat) noexcept;
/// Packs four levels (each clamped to 0..3) into a CALIB_STAT byte.
[[nodiscard]] std::uint8_t encodeCalibrationStatus(const CalibrationStatus& status) noexcept;

/// Raw quaternion w, x, y, z [LSB, 1.0 = 2^14].
struct RawQuaternion {
  std::int16_t w_lsb{0};
  std::int16_t x_lsb{0};
  std::int16_t y_lsb{0};
  std::int16_t z_lsb{0};
  friend bool operator==(const RawQuaternion&, const RawQuaternion&) = default;
};

/// Reads w, x, y, z (int16 little-endian) from the 8 bytes of registers 0x20..0x27.
[[nodiscard]] RawQuaternion decodeRawQuaternion(std::span<const std::uint8_t, 8> bytes) noexcept;
/// Writes w, x, y, z as int16 little-endian.
void encodeRawQuaternion(const RawQuaternion& raw, std::span<std::uint8_t, 8> bytes) noexcept;
/// Scales raw LSB to a (not renormalised) quaternion: component = lsb / 2^14.
[[nodiscard]] Eigen::Quaterniond toQuaternion(const RawQuaternion& raw) noexcept;
/// Rounds each component times 2^14 to the nearest LSB, saturating at the int16 range.
[[nodiscard]] RawQuaternion fromQuaternion(const Eigen::Quaterniond& q) noexcept;

/// A command frame in a fixed buffer.
struct CommandFrame {
  std::array<std::uint8_t, kMaxCommandSize> bytes{};
  std::size_t size{0};  ///< 0 when the request was invalid (empty or longer than kMaxPayload)
  [[nodiscard]] std::span<const std::uint8_t> view() const noexcept { return {bytes.data(), size}; }
};

/// `AA 00 reg len data...`; an empty frame (size 0) when data is empty or longer than kMaxPayload.
[[nodiscard]] CommandFrame encodeWriteCommand(std::uint8_t reg,
                                              std::span<const std::uint8_t> data) noexcept;
/// `AA 01 reg len`; an empty frame (size 0) when length is 0 or larger than kMaxPayload.
[[nodiscard]] CommandFrame encodeReadCommand(std::uint8_t reg, std::size_t length) noexcept;

/// Why a reply could not be decoded.
enum class DecodeError : std::uint8_t {
  kNone,
  kBadStartByte,       ///< first byte is neither 0xBB nor 0xEE
  kUnknownStatusCode,  ///< `EE xx` with xx outside 0x01..0x0A
  kZeroLength,         ///< `BB 00`
  kLengthMismatch,     ///< `BB len` with len different from the requested length
  kUnexpectedData,     ///< a `BB` reply to a write command
};

/// Short name of a decode error (static string).
const char* toString(DecodeError error) noexcept;

/// What a byte sequence holds so far.
enum class ReplyKind : std::uint8_t {
  kIncomplete,  ///< a valid prefix; more bytes are needed
  kData,        ///< `BB len data...` (read success)
  kStatus,      ///< `EE status`
  kInvalid,     ///< not a valid reply; see DecodeError
};

/// Result of decoding the start of a receive buffer.
struct Reply {
  ReplyKind kind{ReplyKind::kIncomplete};
  DecodeError error{DecodeError::kNone};
  ResponseStatus status{ResponseStatus::kReadFail};  ///< valid when kind == kStatus
  std::size_t frame_size{0};                         ///< bytes of the frame (complete replies only)
  std::span<const std::uint8_t> data{};  ///< payload view into the input (kind == kData)
  /// Total frame size implied so far (0 when unknown): lets a reader ask for exactly the rest.
  std::size_t expected_size{0};
};

/// Decodes the reply to a read of `requested_length` bytes from the start of `bytes`.
/// Never reads beyond `bytes`; bytes after the frame are ignored (see frame_size).
[[nodiscard]] Reply decodeReadReply(std::span<const std::uint8_t> bytes,
                                    std::size_t requested_length) noexcept;
/// Decodes the reply to a write command (`EE status`; `BB` is kUnexpectedData).
[[nodiscard]] Reply decodeWriteReply(std::span<const std::uint8_t> bytes) noexcept;

/// AXIS_MAP_CONFIG / AXIS_MAP_SIGN pair (data sheet §3.4).
struct AxisRemap {
  std::uint8_t config{
      kDefaultAxisMapConfig};              ///< bits 1:0 x, 3:2 y, 5:4 z: 0 = chip X, 1 = Y, 2 = Z
  std::uint8_t sign{kDefaultAxisMapSign};  ///< bit 2 x, bit 1 y, bit 0 z: 1 = negative
  friend bool operator==(const AxisRemap&, const AxisRemap&) = default;
};

/// True when config maps x, y, z to three distinct chip axes.
[[nodiscard]] bool isValidAxisRemap(const AxisRemap& remap) noexcept;

/// Rotation whose columns are the remapped device axes expressed in the chip frame, so that a
/// chip-frame orientation R_chip becomes R_chip * axisRemapMatrix(remap). A remap that is not a
/// permutation gives the identity; a left-handed one has determinant -1.
[[nodiscard]] Eigen::Matrix3d axisRemapMatrix(const AxisRemap& remap) noexcept;

}  // namespace softshape::hw::bno055
