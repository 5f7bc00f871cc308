// BNO055 UART codec: golden frames built from the data sheet definitions (§4.7), scaling, decoder
// fuzz.

#include "softshape/hw/bno055/bno055_protocol.hpp"

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <cstdint>
#include <gtest/gtest.h>
#include <random>
#include <vector>

namespace softshape::hw::bno055 {
namespace {

using Bytes = std::vector<std::uint8_t>;

Bytes toBytes(const CommandFrame& f) {
  return {f.bytes.begin(), f.bytes.begin() + static_cast<std::ptrdiff_t>(f.size)};
}

TEST(Bno055Codec, ReadOfQuaternionBlockIsAa0120_08) {
  EXPECT_EQ(toBytes(encodeReadCommand(address(Register::kQuaData), kQuaternionSize)),
            (Bytes{0xAA, 0x01, 0x20, 0x08}));
}

TEST(Bno055Codec, WriteOprModeNdofIsAa003D010C) {
  const std::array<std::uint8_t, 1> data{static_cast<std::uint8_t>(OperatingMode::kNdof)};
  EXPECT_EQ(toBytes(encodeWriteCommand(address(Register::kOprMode), data)),
            (Bytes{0xAA, 0x00, 0x3D, 0x01, 0x0C}));
}

TEST(Bno055Codec, GoldenFramesForSetupRegisters) {
  EXPECT_EQ(toBytes(encodeReadCommand(address(Register::kChipId), 1)),
            (Bytes{0xAA, 0x01, 0x00, 0x01}));
  EXPECT_EQ(toBytes(encodeReadCommand(address(Register::kCalibStat), 1)),
            (Bytes{0xAA, 0x01, 0x35, 0x01}));
  const std::array<std::uint8_t, 1> reset{kSysTriggerResetBit};
  EXPECT_EQ(toBytes(encodeWriteCommand(address(Register::kSysTrigger), reset)),
            (Bytes{0xAA, 0x00, 0x3F, 0x01, 0x20}));
  const std::array<std::uint8_t, 2> remap{0x21, 0x04};
  EXPECT_EQ(toBytes(encodeWriteCommand(address(Register::kAxisMapConfig), remap)),
            (Bytes{0xAA, 0x00, 0x41, 0x02, 0x21, 0x04}));
}

TEST(Bno055Codec, RejectsEmptyAndOverlongRequests) {
  EXPECT_EQ(encodeReadCommand(0x20, 0).size, 0U);
  EXPECT_EQ(encodeReadCommand(0x00, kMaxPayload + 1).size, 0U);
  EXPECT_EQ(encodeReadCommand(0x00, kMaxPayload).size, 4U);
  EXPECT_EQ(encodeWriteCommand(0x3D, {}).size, 0U);
  std::array<std::uint8_t, kMaxPayload + 1> big{};
  EXPECT_EQ(encodeWriteCommand(0x55, big).size, 0U);
  EXPECT_EQ(encodeWriteCommand(0x55, std::span(big).first(kMaxPayload)).size, kMaxCommandSize);
}

TEST(Bno055Codec, RegisterMapMatchesDataSheet) {
  EXPECT_EQ(address(Register::kChipId), 0x00);
  EXPECT_EQ(address(Register::kPageId), 0x07);
  EXPECT_EQ(address(Register::kQuaData), 0x20);
  EXPECT_EQ(address(Register::kLiaData), 0x28);
  EXPECT_EQ(address(Register::kCalibStat), 0x35);
  EXPECT_EQ(address(Register::kUnitSel), 0x3B);
  EXPECT_EQ(address(Register::kOprMode), 0x3D);
  EXPECT_EQ(address(Register::kSysTrigger), 0x3F);
  EXPECT_EQ(address(Register::kAxisMapConfig), 0x41);
  EXPECT_EQ(address(Register::kAxisMapSign), 0x42);
  EXPECT_EQ(kChipIdValue, 0xA0);
  EXPECT_EQ(static_cast<int>(OperatingMode::kImu), 0x08);
  EXPECT_EQ(static_cast<int>(OperatingMode::kNdof), 0x0C);
}

TEST(Bno055Codec, ModeSwitchTimesFollowTable3_6) {
  using std::chrono::milliseconds;
  EXPECT_EQ(modeSwitchTime(OperatingMode::kConfig, OperatingMode::kNdof), milliseconds(7));
  EXPECT_EQ(modeSwitchTime(OperatingMode::kConfig, OperatingMode::kImu), milliseconds(7));
  EXPECT_EQ(modeSwitchTime(OperatingMode::kNdof, OperatingMode::kConfig), milliseconds(19));
  EXPECT_EQ(modeSwitchTime(OperatingMode::kNdof, OperatingMode::kNdof), milliseconds(0));
  EXPECT_EQ(fusionPeriod(OperatingMode::kNdof), milliseconds(10));
  EXPECT_EQ(fusionPeriod(OperatingMode::kImu), milliseconds(10));
  EXPECT_EQ(fusionPeriod(OperatingMode::kCompass), milliseconds(50));
  EXPECT_EQ(fusionPeriod(OperatingMode::kM4g), milliseconds(20));
  EXPECT_EQ(fusionPeriod(OperatingMode::kConfig), milliseconds(0));
}

TEST(Bno055Codec, CalibStatBitFieldsRoundTrip) {
  // SYS 7:6, GYR 5:4, ACC 3:2, MAG 1:0.
  EXPECT_EQ(decodeCalibrationStatus(0xC0), (CalibrationStatus{3, 0, 0, 0}));
  EXPECT_EQ(decodeCalibrationStatus(0x30), (CalibrationStatus{0, 3, 0, 0}));
  EXPECT_EQ(decodeCalibrationStatus(0x0C), (CalibrationStatus{0, 0, 3, 0}));
  EXPECT_EQ(decodeCalibrationStatus(0x03), (CalibrationStatus{0, 0, 0, 3}));
  EXPECT_EQ(decodeCalibrationStatus(0x9E), (CalibrationStatus{2, 1, 3, 2}));
  for (int b = 0; b < 256; ++b) {
    const auto byte = static_cast<std::uint8_t>(b);
    EXPECT_EQ(encodeCalibrationStatus(decodeCalibrationStatus(byte)), byte);
  }
  EXPECT_EQ(encodeCalibrationStatus({7, 7, 7, 7}), 0xFF);  // clamped to 3
}

TEST(Bno055Codec, QuaternionBytesAreInt16LittleEndianWxyz) {
  // w = 1.0 (0x4000), x = -0.5 (0xE000), y = 1 LSB, z = -1 LSB.
  const std::array<std::uint8_t, 8> bytes{0x00, 0x40, 0x00, 0xE0, 0x01, 0x00, 0xFF, 0xFF};
  const RawQuaternion raw = decodeRawQuaternion(bytes);
  EXPECT_EQ(raw, (RawQuaternion{16384, -8192, 1, -1}));
  const Eigen::Quaterniond q = toQuaternion(raw);
  EXPECT_DOUBLE_EQ(q.w(), 1.0);
  EXPECT_DOUBLE_EQ(q.x(), -0.5);
  EXPECT_DOUBLE_EQ(q.y(), 1.0 / 16384.0);
  EXPECT_DOUBLE_EQ(q.z(), -1.0 / 16384.0);
  std::array<std::uint8_t, 8> back{};
  encodeRawQuaternion(raw, back);
  EXPECT_EQ(back, bytes);
}

TEST(Bno055Codec, QuaternionScalingRoundTripWithinHalfLsb) {
  std::mt19937_64 rng(42);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 1000; ++i) {
    Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
    q.normalize();
    const Eigen::Quaterniond back = toQuaternion(fromQuaternion(q));
    EXPECT_LE((back.coeffs() - q.coeffs()).cwiseAbs().maxCoeff(),
              0.5 / kQuaternionLsbPerUnit + 1e-15);
  }
  // Saturation instead of wrap-around.
  EXPECT_EQ(fromQuaternion(Eigen::Quaterniond(3.0, -3.0, 0.0, 0.0)),
            (RawQuaternion{32767, -32768, 0, 0}));
}

TEST(Bno055Codec, DecodesReadReplies) {
  const Bytes ok{0xBB, 0x02, 0x12, 0x34, 0x99};  // trailing byte is not part of the frame
  const Reply r = decodeReadReply(ok, 2);
  EXPECT_EQ(r.kind, ReplyKind::kData);
  EXPECT_EQ(r.frame_size, 4U);
  ASSERT_EQ(r.data.size(), 2U);
  EXPECT_EQ(r.data[0], 0x12);
  EXPECT_EQ(r.data[1], 0x34);

  const Bytes overrun{0xEE, 0x07};
  const Reply s = decodeReadReply(overrun, 8);
  EXPECT_EQ(s.kind, ReplyKind::kStatus);
  EXPECT_EQ(s.status, ResponseStatus::kBusOverRunError);
  EXPECT_EQ(s.frame_size, 2U);
}

TEST(Bno055Codec, ReportsIncompletePrefixesWithTheExpectedSize) {
  const Bytes full{0xBB, 0x08, 1, 2, 3, 4, 5, 6, 7, 8};
  for (std::size_t n = 0; n < full.size(); ++n) {
    const Reply r = decodeReadReply(std::span(full).first(n), 8);
    EXPECT_EQ(r.kind, ReplyKind::kIncomplete) << n;
    if (n >= 2) {
      EXPECT_EQ(r.expected_size, 10U);
    }
  }
  EXPECT_EQ(decodeReadReply(full, 8).kind, ReplyKind::kData);
  EXPECT_EQ(decodeWriteReply(Bytes{0xEE}).kind, ReplyKind::kIncomplete);
}

TEST(Bno055Codec, RejectsEveryMalformedReplyClassWithATypedError) {
  EXPECT_EQ(decodeReadReply(Bytes{0x00, 0x01}, 1).error, DecodeError::kBadStartByte);
  EXPECT_EQ(decodeReadReply(Bytes{0xAA}, 1).error, DecodeError::kBadStartByte);
  EXPECT_EQ(decodeReadReply(Bytes{0xEE, 0x00}, 1).error, DecodeError::kUnknownStatusCode);
  EXPECT_EQ(decodeReadReply(Bytes{0xEE, 0x0B}, 1).error, DecodeError::kUnknownStatusCode);
  EXPECT_EQ(decodeReadReply(Bytes{0xBB, 0x00}, 1).error, DecodeError::kZeroLength);
  EXPECT_EQ(decodeReadReply(Bytes{0xBB, 0x07}, 8).error, DecodeError::kLengthMismatch);
  EXPECT_EQ(decodeWriteReply(Bytes{0xBB, 0x01, 0x00}).error, DecodeError::kUnexpectedData);
  EXPECT_EQ(decodeWriteReply(Bytes{0x55}).error, DecodeError::kBadStartByte);
  for (const Reply& r : {decodeReadReply(Bytes{0x00}, 1), decodeWriteReply(Bytes{0xEE, 0x0C})}) {
    EXPECT_EQ(r.kind, ReplyKind::kInvalid);
  }
  const Reply ok = decodeWriteReply(Bytes{0xEE, 0x01});
  EXPECT_EQ(ok.kind, ReplyKind::kStatus);
  EXPECT_EQ(ok.status, ResponseStatus::kWriteSuccess);
  EXPECT_STREQ(toString(ResponseStatus::kBusOverRunError), "BUS_OVER_RUN_ERROR");
  EXPECT_STREQ(toString(OperatingMode::kNdof), "NDOF");
}

// Seeded random fuzz: random and mutated byte strings never crash, never read out of bounds, and
// every outcome is self-consistent.
TEST(Bno055Codec, FuzzedRepliesDecodeConsistently) {
  std::mt19937_64 rng(20261212);
  std::uniform_int_distribution<int> byte(0, 255);
  std::uniform_int_distribution<std::size_t> size(0, kMaxReplySize + 4);
  std::uniform_int_distribution<std::size_t> req(1, kMaxPayload);
  std::array<std::uint8_t, kMaxReplySize + 4> buf{};
  for (int it = 0; it < 200000; ++it) {
    const std::size_t n = size(rng);
    const std::size_t requested = req(rng);
    for (std::size_t i = 0; i < n; ++i) buf[i] = static_cast<std::uint8_t>(byte(rng));
    if (n > 0 && it % 3 == 0) buf[0] = (it % 2 == 0) ? kReadResponse : kStatusResponse;
    if (n > 1 && it % 6 == 0) buf[1] = static_cast<std::uint8_t>(requested);
    const std::span<const std::uint8_t> in(buf.data(), n);
    const Reply r = decodeReadReply(in, requested);
    switch (r.kind) {
      case ReplyKind::kData:
        ASSERT_EQ(r.error, DecodeError::kNone);
        ASSERT_EQ(r.data.size(), requested);
        ASSERT_EQ(r.frame_size, requested + 2);
        ASSERT_LE(r.frame_size, n);
        ASSERT_EQ(r.data.data(), buf.data() + 2);
        break;
      case ReplyKind::kStatus:
        ASSERT_EQ(r.frame_size, 2U);
        ASSERT_TRUE(isKnownStatus(static_cast<std::uint8_t>(r.status)));
        ASSERT_EQ(buf[0], kStatusResponse);
        break;
      case ReplyKind::kIncomplete:
        ASSERT_EQ(r.error, DecodeError::kNone);
        ASSERT_LT(n, requested + 2);
        if (r.expected_size != 0) {
          ASSERT_GT(r.expected_size, n);
        }
        break;
      case ReplyKind::kInvalid:
        ASSERT_NE(r.error, DecodeError::kNone);
        break;
    }
    const Reply w = decodeWriteReply(in);
    ASSERT_TRUE(w.kind != ReplyKind::kData);
    if (w.kind == ReplyKind::kStatus) {
      ASSERT_EQ(w.frame_size, 2U);
    }
  }
}

TEST(Bno055Codec, AxisRemapMatrixIsThePermutationWithSigns) {
  EXPECT_TRUE(axisRemapMatrix({}).isIdentity());
  // Swap x and y (config: x <- Y (01), y <- X (00), z <- Z (10)) = 0b10'00'01 = 0x21; negate z
  // (sign bit 0) to keep it right-handed.
  const AxisRemap swap{0x21, 0x01};
  ASSERT_TRUE(isValidAxisRemap(swap));
  Eigen::Matrix3d expected;
  expected << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  EXPECT_TRUE(axisRemapMatrix(swap).isApprox(expected));
  EXPECT_DOUBLE_EQ(axisRemapMatrix(swap).determinant(), 1.0);
  EXPECT_FALSE(isValidAxisRemap({0x00, 0x00}));  // all axes X
  EXPECT_FALSE(isValidAxisRemap({0x3F, 0x00}));  // axis code 3
}

}  // namespace
}  // namespace softshape::hw::bno055
