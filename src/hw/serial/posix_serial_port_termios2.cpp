// termios2 / BOTHER custom baud rates. Kept alone in this translation unit because <asm/termbits.h>
// clashes with glibc's <termios.h>.

#include <asm/termbits.h>
#include <cerrno>
#include <cstdint>
#include <sys/ioctl.h>

namespace softshape::hw::posix {

int setCustomBaud(int fd, std::uint32_t baud) noexcept {
  struct termios2 tio {};
  if (ioctl(fd, TCGETS2, &tio) != 0) return errno;
  tio.c_cflag &= ~static_cast<tcflag_t>(CBAUD);
  tio.c_cflag |= BOTHER;
  tio.c_ispeed = baud;
  tio.c_ospeed = baud;
  if (ioctl(fd, TCSETS2, &tio) != 0) return errno;
  return 0;
}

}  // namespace softshape::hw::posix
