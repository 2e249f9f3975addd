#pragma once
// The cause of a failed write, for the messages of every file writer.
#include <string>

namespace gp {

// strerror(err), saying first what it means for a file being written for a
// full disk, a quota and a file-size limit: "disk full (No space left on device)".
std::string io_error_text(int err);

}  // namespace gp
