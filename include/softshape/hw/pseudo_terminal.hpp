#pragma once
// A pseudo-terminal pair for device emulators (notes §3.4): the master side is a SerialPort, the
// slave path is what a client (a PosixSerialPort, the DynamixelSDK, ...) opens.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>

#include "softshape/core/expected.hpp"
#include "softshape/hw/serial_port.hpp"

namespace softshape::hw {

/// posix_openpt/grantpt/unlockpt pair. The slave is kept open (and raw) for the whole lifetime, so
/// the master never sees EIO when a client closes and re-opens the slave.
class PseudoTerminal final : public SerialPort {
 public:
  /// Creates the pair. `nominal_baud` [bit/s] is only reported by baudRate() (a pty does not pace
  /// bytes; emulators add wire time themselves). It is also stored on the slave's termios.
  static Expected<std::unique_ptr<PseudoTerminal>> open(std::uint32_t nominal_baud);

  ~PseudoTerminal() override;

  /// Master side I/O.
  [[nodiscard]] IoStatus write(std::span<const std::uint8_t> bytes) noexcept override;
  [[nodiscard]] IoStatus read(std::span<std::uint8_t> buffer,
                              std::chrono::nanoseconds timeout,
                              std::size_t& bytes_read) noexcept override;
  void flushInput() noexcept override;
  [[nodiscard]] std::uint32_t baudRate() const noexcept override { return baud_; }

  /// Path of the slave side, e.g. /dev/pts/7.
  [[nodiscard]] const std::string& slavePath() const noexcept { return slave_path_; }
  /// Master file descriptor (non-blocking).
  [[nodiscard]] int masterFd() const noexcept { return master_fd_; }

 private:
  PseudoTerminal(int master_fd, int slave_fd, std::string slave_path, std::uint32_t baud);

  int master_fd_{-1};
  int slave_fd_{-1};
  std::string slave_path_;
  std::uint32_t baud_{0};
};

}  // namespace softshape::hw
