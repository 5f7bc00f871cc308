#include <algorithm>
#include <array>
#include <chrono>
#include <cstdint>
#include <gtest/gtest.h>
#include <poll.h>
#include <string>

#include "softshape/hw/serial/posix_serial_port.hpp"
#include "softshape/hw/serial/pseudo_terminal.hpp"

namespace softshape::hw {
namespace {

using namespace std::chrono_literals;

TEST(IoStatusTest, EveryStatusHasADistinctName) {
  const std::array all{IoStatus::kOk,
                       IoStatus::kTimeout,
                       IoStatus::kCrcError,
                       IoStatus::kMalformed,
                       IoStatus::kDeviceError,
                       IoStatus::kStale,
                       IoStatus::kClosed,
                       IoStatus::kIoError};
  for (std::size_t i = 0; i < all.size(); ++i) {
    for (std::size_t j = i + 1; j < all.size(); ++j) {
      EXPECT_STRNE(toString(all[i]), toString(all[j]));
    }
  }
  EXPECT_STREQ(toString(IoStatus::kTimeout), "timeout");
}

TEST(PosixSerialPortTest, OpenMissingDeviceNamesPathAndErrno) {
  auto port = PosixSerialPort::open("/dev/does-not-exist-softshape", 1'000'000);
  ASSERT_FALSE(port);
  EXPECT_NE(port.error().message.find("/dev/does-not-exist-softshape"), std::string::npos);
  EXPECT_NE(port.error().message.find("No such file"), std::string::npos);
}

TEST(PosixSerialPortTest, OpenNonTerminalIsRefused) {
  auto port = PosixSerialPort::open("/dev/null", 57'600);
  ASSERT_FALSE(port);
  EXPECT_NE(port.error().message.find("tcgetattr"), std::string::npos);
}

TEST(PosixSerialPortTest, StandardBaudConstants) {
  EXPECT_NE(posix::standardBaudConstant(57'600), 0u);
  EXPECT_NE(posix::standardBaudConstant(1'000'000), 0u);
  EXPECT_NE(posix::standardBaudConstant(4'000'000), 0u);
  EXPECT_EQ(posix::standardBaudConstant(4'500'000), 0u);
  EXPECT_EQ(posix::standardBaudConstant(123'456), 0u);
}

TEST(PosixSerialPortTest, LatencyTimerOnlyForTtyUsb) {
  EXPECT_FALSE(readFtdiLatencyTimerMs("/dev/pts/3").has_value());
  EXPECT_FALSE(readFtdiLatencyTimerMs("/dev/ttyUSB987").has_value());  // no such sysfs file
}

class PtyTest : public ::testing::Test {
 protected:
  void SetUp() override {
    auto pty = PseudoTerminal::open(4'000'000);
    ASSERT_TRUE(pty) << pty.error().message;
    pty_ = std::move(pty.value());
  }
  std::unique_ptr<PseudoTerminal> pty_;
};

TEST_F(PtyTest, BytesFlowBothWaysUnmodified) {
  auto client = PosixSerialPort::open(pty_->slavePath(), 4'000'000);
  ASSERT_TRUE(client) << client.error().message;
  EXPECT_FALSE(client.value()->latencyTimerMs().has_value());  // no sysfs file for a pty
  EXPECT_FALSE(client.value()->lowLatencyFlag().has_value());  // TIOCGSERIAL: ENOTTY on a pty
  EXPECT_FALSE(client.value()->usesCustomBaud());
  // Bytes a cooked tty would alter: CR, LF, ^C, ^D, XON/XOFF, 0xFF.
  const std::array<std::uint8_t, 8> out{0x0D, 0x0A, 0x03, 0x04, 0x11, 0x13, 0xFF, 0x00};
  ASSERT_EQ(client.value()->write(out), IoStatus::kOk);
  std::array<std::uint8_t, 16> in{};
  std::size_t total = 0;
  while (total < out.size()) {
    std::size_t n = 0;
    ASSERT_EQ(pty_->read(std::span(in).subspan(total), 1s, n), IoStatus::kOk);
    total += n;
  }
  EXPECT_TRUE(std::equal(out.begin(), out.end(), in.begin()));

  ASSERT_EQ(pty_->write(out), IoStatus::kOk);
  total = 0;
  while (total < out.size()) {
    std::size_t n = 0;
    ASSERT_EQ(client.value()->read(std::span(in).subspan(total), 1s, n), IoStatus::kOk);
    total += n;
  }
  EXPECT_TRUE(std::equal(out.begin(), out.end(), in.begin()));
}

TEST_F(PtyTest, ReadTimesOutWithNothingRead) {
  auto client = PosixSerialPort::open(pty_->slavePath(), 1'000'000);
  ASSERT_TRUE(client);
  std::array<std::uint8_t, 4> in{};
  std::size_t n = 99;
  EXPECT_EQ(client.value()->read(in, 2ms, n), IoStatus::kTimeout);
  EXPECT_EQ(n, 0u);
}

TEST_F(PtyTest, CustomBaudGoesThroughTermios2) {
  auto client = PosixSerialPort::open(pty_->slavePath(), 4'500'000);
  ASSERT_TRUE(client) << client.error().message;
  EXPECT_TRUE(client.value()->usesCustomBaud());
  EXPECT_EQ(client.value()->baudRate(), 4'500'000u);
}

TEST_F(PtyTest, MasterSurvivesClientReopen) {
  for (int i = 0; i < 2; ++i) {
    auto client = PosixSerialPort::open(pty_->slavePath(), 1'000'000);
    ASSERT_TRUE(client);
  }
  // The slave is still held open by the PseudoTerminal, so the master times out instead of EIO.
  std::array<std::uint8_t, 4> in{};
  std::size_t n = 0;
  EXPECT_EQ(pty_->read(in, 1ms, n), IoStatus::kTimeout);
}

TEST_F(PtyTest, FlushInputDiscardsPendingBytes) {
  auto client = PosixSerialPort::open(pty_->slavePath(), 1'000'000);
  ASSERT_TRUE(client);
  const std::array<std::uint8_t, 3> out{1, 2, 3};
  ASSERT_EQ(pty_->write(out), IoStatus::kOk);
  // Wait until the bytes are visible, then flush them.
  std::array<std::uint8_t, 1> probe{};
  pollfd pfd{client.value()->fd(), POLLIN, 0};
  ASSERT_EQ(::poll(&pfd, 1, 1000), 1);
  client.value()->flushInput();
  std::size_t n = 0;
  EXPECT_EQ(client.value()->read(probe, 1ms, n), IoStatus::kTimeout);
}

}  // namespace
}  // namespace softshape::hw
