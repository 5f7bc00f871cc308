#include "softshape/hw/serial/posix_serial_port.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <linux/serial.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <termios.h>
#include <unistd.h>
#include <utility>

namespace softshape::hw {

namespace {

std::string errnoText(int err) {
  return std::string(std::strerror(err));
}

Error openError(const std::string& path, const char* step, int err) {
  return Error{"serial port '" + path + "': " + step + " failed: " + errnoText(err)};
}

}  // namespace

namespace posix {

unsigned int standardBaudConstant(std::uint32_t baud) noexcept {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 460800:
      return B460800;
    case 500000:
      return B500000;
    case 576000:
      return B576000;
    case 921600:
      return B921600;
    case 1000000:
      return B1000000;
    case 1152000:
      return B1152000;
    case 1500000:
      return B1500000;
    case 2000000:
      return B2000000;
    case 2500000:
      return B2500000;
    case 3000000:
      return B3000000;
    case 3500000:
      return B3500000;
    case 4000000:
      return B4000000;
    default:
      return 0;
  }
}

IoStatus writeAll(int fd, std::span<const std::uint8_t> bytes) noexcept {
  if (fd < 0) return IoStatus::kClosed;
  std::size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      pollfd pfd{fd, POLLOUT, 0};
      const int r = ::poll(&pfd, 1, 100);
      if (r < 0 && errno != EINTR) return IoStatus::kIoError;
      if (r > 0 && (pfd.revents & (POLLERR | POLLHUP | POLLNVAL)) != 0) return IoStatus::kClosed;
      continue;
    }
    if (n < 0 && (errno == EIO || errno == EBADF)) return IoStatus::kClosed;
    return IoStatus::kIoError;
  }
  return IoStatus::kOk;
}

IoStatus readSome(int fd,
                  std::span<std::uint8_t> buffer,
                  std::chrono::nanoseconds timeout,
                  std::size_t& bytes_read,
                  const Clock& clock) noexcept {
  bytes_read = 0;
  if (fd < 0) return IoStatus::kClosed;
  if (buffer.empty()) return IoStatus::kOk;
  const Clock::TimePoint deadline = clock.now() + timeout;
  bool poll_said_readable = false;
  for (;;) {
    const ssize_t n = ::read(fd, buffer.data(), buffer.size());
    if (n > 0) {
      bytes_read = static_cast<std::size_t>(n);
      return IoStatus::kOk;
    }
    if (n == 0) {
      // A raw tty with VMIN = VTIME = 0 returns 0 when empty; 0 right after poll() reported
      // readable means end of file (the other side hung up).
      if (poll_said_readable) return IoStatus::kClosed;
    } else {
      if (errno == EINTR) continue;
      if (errno == EIO || errno == EBADF) return IoStatus::kClosed;
      if (errno != EAGAIN && errno != EWOULDBLOCK) return IoStatus::kIoError;
    }
    // ppoll() waits the exact remaining time (poll() would round to milliseconds).
    const auto left = deadline - clock.now();
    if (left <= std::chrono::nanoseconds::zero()) return IoStatus::kTimeout;
    const auto left_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(left).count();
    timespec ts{static_cast<time_t>(left_ns / 1'000'000'000),
                static_cast<long>(left_ns % 1'000'000'000)};
    pollfd pfd{fd, POLLIN, 0};
    const int r = ::ppoll(&pfd, 1, &ts, nullptr);
    if (r < 0) {
      if (errno == EINTR) continue;
      return IoStatus::kIoError;
    }
    if (r == 0) return IoStatus::kTimeout;
    if ((pfd.revents & POLLNVAL) != 0) return IoStatus::kClosed;
    if ((pfd.revents & POLLIN) == 0 && (pfd.revents & (POLLERR | POLLHUP)) != 0) {
      return IoStatus::kClosed;
    }
    poll_said_readable = true;
  }
}

FdSerialPort::~FdSerialPort() {
  if (fd_ >= 0) ::close(fd_);
}

IoStatus FdSerialPort::write(std::span<const std::uint8_t> bytes) noexcept {
  return writeAll(fd_, bytes);
}

IoStatus FdSerialPort::read(std::span<std::uint8_t> buffer,
                            std::chrono::nanoseconds timeout,
                            std::size_t& bytes_read) noexcept {
  return readSome(fd_, buffer, timeout, bytes_read, *clock_);
}

void FdSerialPort::flushInput() noexcept {
  if (fd_ >= 0) ::tcflush(fd_, TCIFLUSH);
}

}  // namespace posix

std::optional<int> readFtdiLatencyTimerMs(const std::string& device_path) {
  const auto slash = device_path.find_last_of('/');
  const std::string name = slash == std::string::npos ? device_path : device_path.substr(slash + 1);
  if (name.rfind("ttyUSB", 0) != 0) return std::nullopt;
  std::ifstream in("/sys/bus/usb-serial/devices/" + name + "/latency_timer");
  int value = 0;
  if (!(in >> value)) return std::nullopt;
  return value;
}

Expected<std::unique_ptr<PosixSerialPort>> PosixSerialPort::open(const std::string& path,
                                                                 std::uint32_t baud,
                                                                 const Clock& clock) {
  if (baud == 0) return Error{"serial port '" + path + "': baud rate 0 is not valid"};
  const int fd = ::open(path.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) return openError(path, "open()", errno);

  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) {
    const int err = errno;
    ::close(fd);
    return openError(path, "tcgetattr() (not a terminal?)", err);
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  const unsigned int speed = posix::standardBaudConstant(baud);
  const bool custom = speed == 0;
  if (!custom) {
    if (::cfsetispeed(&tio, speed) != 0 || ::cfsetospeed(&tio, speed) != 0) {
      const int err = errno;
      ::close(fd);
      return openError(path, "cfsetspeed()", err);
    }
  }
  if (::tcsetattr(fd, TCSANOW, &tio) != 0) {
    const int err = errno;
    ::close(fd);
    return openError(path, "tcsetattr()", err);
  }
  if (custom) {
    const int err = posix::setCustomBaud(fd, baud);
    if (err != 0) {
      ::close(fd);
      return Error{"serial port '" + path + "': custom baud " + std::to_string(baud) +
                   " (termios2/BOTHER) failed: " + errnoText(err)};
    }
  }
  ::tcflush(fd, TCIOFLUSH);
  auto port = std::unique_ptr<PosixSerialPort>(new PosixSerialPort(fd, path, baud, clock));
  port->custom_baud_ = custom;
  port->latency_timer_ms_ = readFtdiLatencyTimerMs(path);
  serial_struct ss{};
  if (::ioctl(fd, TIOCGSERIAL, &ss) == 0)
    port->low_latency_ = (static_cast<unsigned>(ss.flags) & ASYNC_LOW_LATENCY) != 0;
  return port;
}

PosixSerialPort::PosixSerialPort(int fd, std::string path, std::uint32_t baud, const Clock& clock)
    : FdSerialPort(fd, baud, clock), path_(std::move(path)) {}

}  // namespace softshape::hw
