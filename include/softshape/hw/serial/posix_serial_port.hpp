#pragma once
// A POSIX serial port (termios raw mode, O_NONBLOCK, ppoll() up to a deadline on a Clock).

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "softshape/core/clock.hpp"
#include "softshape/core/expected.hpp"
#include "softshape/hw/serial/serial_port.hpp"

namespace softshape::hw {

namespace posix {

/// Writes every byte to a non-blocking fd, polling for POLLOUT when the kernel queue is full.
[[nodiscard]] IoStatus writeAll(int fd, std::span<const std::uint8_t> bytes) noexcept;

/// Reads at most buffer.size() bytes from a non-blocking fd, waiting up to `timeout` for at least
/// one byte. The deadline is `clock.now() + timeout`; ppoll() waits the time left on that clock and
/// is re-armed after EINTR, so the wait ends at the deadline (or, on a clock that does not move by
/// itself, after one wait of the time left). EOF/EIO/POLLHUP → kClosed.
[[nodiscard]] IoStatus readSome(int fd,
                                std::span<std::uint8_t> buffer,
                                std::chrono::nanoseconds timeout,
                                std::size_t& bytes_read,
                                const Clock& clock) noexcept;

/// The Bxxx speed_t constant for a standard rate, 0 when `baud` has none.
[[nodiscard]] unsigned int standardBaudConstant(std::uint32_t baud) noexcept;

/// Sets an arbitrary rate with TCGETS2/TCSETS2 and BOTHER (own translation unit: <asm/termbits.h>
/// clashes with <termios.h>). Returns 0 or the errno value.
[[nodiscard]] int setCustomBaud(int fd, std::uint32_t baud) noexcept;

/// A SerialPort over one non-blocking file descriptor it owns (closed by the destructor): write()
/// is writeAll(), read() is readSome() on the port's clock, flushInput() is tcflush(TCIFLUSH). The
/// base of PosixSerialPort and PseudoTerminal (its master side, always on steadyClock()).
class FdSerialPort : public SerialPort {
 public:
  ~FdSerialPort() override;

  [[nodiscard]] IoStatus write(std::span<const std::uint8_t> bytes) noexcept override;
  [[nodiscard]] IoStatus read(std::span<std::uint8_t> buffer,
                              std::chrono::nanoseconds timeout,
                              std::size_t& bytes_read) noexcept override;
  void flushInput() noexcept override;
  [[nodiscard]] std::uint32_t baudRate() const noexcept override { return baud_; }

 protected:
  /// Takes ownership of `fd` (-1: every call reports kClosed). Read deadlines are on `clock`, which
  /// must outlive the port.
  FdSerialPort(int fd, std::uint32_t baud, const Clock& clock) noexcept
      : fd_(fd), baud_(baud), clock_(&clock) {}
  [[nodiscard]] int ownedFd() const noexcept { return fd_; }

 private:
  int fd_{-1};
  std::uint32_t baud_{0};
  const Clock* clock_;
};

}  // namespace posix

/// A serial line opened with O_RDWR|O_NOCTTY|O_NONBLOCK in raw mode (cfmakeraw, CS8, CLOCAL|CREAD,
/// no CRTSCTS, VMIN = VTIME = 0). Standard rates use the Bxxx constants (up to B4000000); any other
/// rate (e.g. 4.5 Mbps) goes through termios2/BOTHER.
class PosixSerialPort final : public posix::FdSerialPort {
 public:
  /// Opens `path` at `baud` [bit/s]; read deadlines are on `clock` (which must outlive the port).
  /// The error names the path, the step and the errno text.
  static Expected<std::unique_ptr<PosixSerialPort>> open(const std::string& path,
                                                         std::uint32_t baud,
                                                         const Clock& clock = steadyClock());

  /// The device path given to open().
  [[nodiscard]] const std::string& path() const noexcept { return path_; }
  /// The file descriptor (for poll() by callers that multiplex).
  [[nodiscard]] int fd() const noexcept { return ownedFd(); }
  /// FTDI latency timer [ms] read from /sys/bus/usb-serial/devices/ttyUSBn/latency_timer at open;
  /// empty for devices without one (pseudo-terminals, non-FTDI adapters).
  [[nodiscard]] std::optional<int> latencyTimerMs() const noexcept { return latency_timer_ms_; }
  /// ASYNC_LOW_LATENCY flag from TIOCGSERIAL at open; empty where the ioctl is not supported
  /// (ENOTTY on a pseudo-terminal).
  [[nodiscard]] std::optional<bool> lowLatencyFlag() const noexcept { return low_latency_; }
  /// True when the rate was set through termios2/BOTHER rather than a Bxxx constant.
  [[nodiscard]] bool usesCustomBaud() const noexcept { return custom_baud_; }

 private:
  PosixSerialPort(int fd, std::string path, std::uint32_t baud, const Clock& clock);

  std::string path_;
  std::optional<int> latency_timer_ms_;
  std::optional<bool> low_latency_;
  bool custom_baud_{false};
};

/// Reads the FTDI latency timer [ms] of a tty path (e.g. /dev/ttyUSB0 → .../ttyUSB0/latency_timer).
/// Empty when the device is not a ttyUSB or the sysfs file is absent or unreadable.
std::optional<int> readFtdiLatencyTimerMs(const std::string& device_path);

}  // namespace softshape::hw
