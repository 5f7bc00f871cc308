#include "softshape/hw/serial/pseudo_terminal.hpp"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <termios.h>
#include <unistd.h>
#include <utility>

#include "softshape/hw/serial/posix_serial_port.hpp"

namespace softshape::hw {

namespace {
Error ptyError(const char* step, int err) {
  return Error{std::string("pseudo-terminal: ") + step + " failed: " + std::strerror(err)};
}
}  // namespace

Expected<std::unique_ptr<PseudoTerminal>> PseudoTerminal::open(std::uint32_t nominal_baud) {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY);
  if (master < 0) return ptyError("posix_openpt()", errno);
  auto fail = [master](const char* step) {
    const int err = errno;
    ::close(master);
    return ptyError(step, err);
  };
  if (::grantpt(master) != 0) return fail("grantpt()");
  if (::unlockpt(master) != 0) return fail("unlockpt()");
  char name[128] = {};
  if (::ptsname_r(master, name, sizeof(name)) != 0) return fail("ptsname_r()");
  if (::fcntl(master, F_SETFD, FD_CLOEXEC) != 0) return fail("fcntl(FD_CLOEXEC)");
  const int flags = ::fcntl(master, F_GETFL);
  if (flags < 0 || ::fcntl(master, F_SETFL, flags | O_NONBLOCK) != 0)
    return fail("fcntl(O_NONBLOCK)");

  const int slave = ::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (slave < 0) return fail("open(slave)");
  // A fresh slave is canonical with ECHO on: make it raw so no byte is echoed or edited.
  termios tio{};
  if (::tcgetattr(slave, &tio) != 0) {
    const int err = errno;
    ::close(slave);
    ::close(master);
    return ptyError("tcgetattr(slave)", err);
  }
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  const unsigned int speed = posix::standardBaudConstant(nominal_baud);
  if (speed != 0) {
    ::cfsetispeed(&tio, speed);
    ::cfsetospeed(&tio, speed);
  }
  if (::tcsetattr(slave, TCSANOW, &tio) != 0) {
    const int err = errno;
    ::close(slave);
    ::close(master);
    return ptyError("tcsetattr(slave)", err);
  }
  return std::unique_ptr<PseudoTerminal>(new PseudoTerminal(master, slave, name, nominal_baud));
}

PseudoTerminal::PseudoTerminal(int master_fd,
                               int slave_fd,
                               std::string slave_path,
                               std::uint32_t baud)
    : FdSerialPort(master_fd, baud, steadyClock()),
      slave_fd_(slave_fd),
      slave_path_(std::move(slave_path)) {}

PseudoTerminal::~PseudoTerminal() {
  if (slave_fd_ >= 0) ::close(slave_fd_);
}

}  // namespace softshape::hw
