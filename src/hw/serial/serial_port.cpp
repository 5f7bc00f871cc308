#include "softshape/hw/serial/serial_port.hpp"

namespace softshape::hw {

const char* toString(IoStatus status) noexcept {
  switch (status) {
    case IoStatus::kOk:
      return "ok";
    case IoStatus::kTimeout:
      return "timeout";
    case IoStatus::kCrcError:
      return "crc error";
    case IoStatus::kMalformed:
      return "malformed";
    case IoStatus::kDeviceError:
      return "device error";
    case IoStatus::kStale:
      return "stale";
    case IoStatus::kClosed:
      return "closed";
    case IoStatus::kIoError:
      return "io error";
  }
  return "unknown";
}

}  // namespace softshape::hw
