#pragma once
// A pseudo-terminal pair for device emulators: the master side is a SerialPort, the
// slave path is what a client (a PosixSerialPort, the DynamixelSDK, ...) opens.

#include <cstdint>
#include <memory>
#include <string>

#include "softshape/core/expected.hpp"
#include "softshape/hw/serial/posix_serial_port.hpp"

namespace softshape::hw {

/// posix_openpt/grantpt/unlockpt pair. The slave is kept open (and raw) for the whole lifetime, so
/// the master never sees EIO when a client closes and re-opens the slave.
class PseudoTerminal final : public posix::FdSerialPort {
 public:
  /// Creates the pair. `nominal_baud` [bit/s] is only reported by baudRate() (a pty does not pace
  /// bytes; emulators add wire time themselves). It is also stored on the slave's termios.
  static Expected<std::unique_ptr<PseudoTerminal>> open(std::uint32_t nominal_baud);

  /// Closes the slave, then (the base) the master.
  ~PseudoTerminal() override;

  // write(), read(), flushInput() and baudRate() (FdSerialPort) act on the master side.

  /// Path of the slave side, e.g. /dev/pts/7.
  [[nodiscard]] const std::string& slavePath() const noexcept { return slave_path_; }
  /// Master file descriptor (non-blocking).
  [[nodiscard]] int masterFd() const noexcept { return ownedFd(); }

 private:
  PseudoTerminal(int master_fd, int slave_fd, std::string slave_path, std::uint32_t baud);

  int slave_fd_{-1};
  std::string slave_path_;
};

}  // namespace softshape::hw
