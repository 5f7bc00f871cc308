#pragma once
// Byte transport seam: real POSIX serial ports, pseudo-terminals and scripted fakes implement it.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <span>

namespace softshape::hw {

/// Outcome of one I/O operation or device transaction (error tier 3: no exceptions in the loop).
enum class IoStatus {
  kOk,
  kTimeout,      ///< nothing (or not enough) arrived before the deadline
  kCrcError,     ///< a frame arrived with a bad checksum
  kMalformed,    ///< bytes arrived that do not form a valid frame
  kDeviceError,  ///< the device answered with an error status
  kStale,        ///< the device answered, but with a sample already seen
  kClosed,       ///< the port is not open or the peer went away
  kIoError,      ///< the operating system reported an error
};

/// Human-readable name of a status (static string).
const char* toString(IoStatus status) noexcept;

/// A byte stream to one serial line.
class SerialPort {
 public:
  SerialPort() = default;
  SerialPort(const SerialPort&) = delete;
  SerialPort& operator=(const SerialPort&) = delete;
  SerialPort(SerialPort&&) = delete;
  SerialPort& operator=(SerialPort&&) = delete;
  virtual ~SerialPort() = default;

  /// Writes every byte (blocking until the kernel took them) or reports why not.
  [[nodiscard]] virtual IoStatus write(std::span<const std::uint8_t> bytes) noexcept = 0;

  /// Reads at most buffer.size() bytes; waits up to `timeout` for at least one byte.
  /// `bytes_read` is set to the number of bytes stored (0 on timeout).
  [[nodiscard]] virtual IoStatus read(std::span<std::uint8_t> buffer,
                                      std::chrono::nanoseconds timeout,
                                      std::size_t& bytes_read) noexcept = 0;

  /// Discards any bytes received but not yet read.
  virtual void flushInput() noexcept = 0;

  /// Nominal line rate [bit/s] (used for wire-time estimates and timeouts).
  [[nodiscard]] virtual std::uint32_t baudRate() const noexcept = 0;
};

}  // namespace softshape::hw
