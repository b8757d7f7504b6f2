#include "drivers/base/status.h"

#include <cstring>

namespace omninav {

Status Status::FromErrno(int err, const std::string& context) {
  if (err < 0) err = -err;
  if (err == 0) err = EIO;
  return {err, context + ": " + std::strerror(err)};
}

std::string Status::ToString() const {
  if (ok()) return "ok";
  return message_ + " [" + std::to_string(code_) + "]";
}

}  // namespace omninav
