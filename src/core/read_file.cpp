#include "softshape/core/read_file.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <string>
#include <sys/stat.h>
#include <unistd.h>

namespace softshape {

Expected<std::string> readFileBounded(const std::string& path,
                                      std::uint64_t max_bytes,
                                      const std::string& what) {
  const auto failure = [&](int err) {
    return Error{path + ": cannot read the " + what + ": " + std::strerror(err)};
  };
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return failure(errno);
  class Closer {
   public:
    explicit Closer(int f) : fd_(f) {}
    Closer(const Closer&) = delete;
    Closer& operator=(const Closer&) = delete;
    Closer(Closer&&) = delete;
    Closer& operator=(Closer&&) = delete;
    ~Closer() { (void)::close(fd_); }

   private:
    int fd_;
  } closer{fd};
  struct stat st {};
  if (::fstat(fd, &st) != 0) return failure(errno);
  if (!S_ISREG(st.st_mode))
    return Error{path + ": cannot read the " + what + ": not a regular file"};
  const auto size = static_cast<std::uint64_t>(st.st_size);
  if (size > max_bytes)
    return Error{path + ": " + std::to_string(size) + " bytes exceed the limit of " +
                 std::to_string(max_bytes) + " bytes for a " + what};
  std::string text(static_cast<std::size_t>(size), '\0');
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = ::read(fd, text.data() + done, text.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return failure(errno);
    if (n == 0) break;  // the file shrank while being read: what is there
    done += static_cast<std::size_t>(n);
  }
  text.resize(done);
  return text;
}

}  // namespace softshape
