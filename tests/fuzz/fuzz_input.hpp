#pragma once
// The fuzzer's bytes as a file: the readers take a path, so each input is
// written to an anonymous in-memory file (memfd) and read back through
// /proc/self/fd/N, with no disk I/O and nothing left behind.
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace gp::fuzz {

inline std::string as_file(const std::uint8_t* data, std::size_t size) {
  static const int fd = [] {
    const int f = ::memfd_create("gp_fuzz_input", 0);
    if (f < 0) {
      std::perror("memfd_create");
      std::abort();
    }
    return f;
  }();
  if (::ftruncate(fd, 0) != 0) std::abort();
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::pwrite(fd, data + done, size - done, static_cast<off_t>(done));
    if (n <= 0) std::abort();
    done += static_cast<std::size_t>(n);
  }
  return "/proc/self/fd/" + std::to_string(fd);
}

// An exception the reader was not meant to throw for bad input: report it
// and abort, so that libFuzzer records the input as a crash.
[[noreturn]] inline void unexpected(const char* reader, const char* what) {
  std::fprintf(stderr, "%s threw an unexpected exception: %s\n", reader, what);
  std::abort();
}

}  // namespace gp::fuzz
