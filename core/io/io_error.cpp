#include "core/io/io_error.hpp"

#include <cerrno>
#include <cstring>

namespace gp {

std::string io_error_text(int err) {
  const std::string what = std::strerror(err);
  switch (err) {
    case ENOSPC: return "disk full (" + what + ")";
    case EDQUOT: return "disk quota exceeded (" + what + ")";
    case EFBIG: return "file larger than allowed, e.g. by ulimit -f (" + what + ")";
    default: return what;
  }
}

}  // namespace gp
