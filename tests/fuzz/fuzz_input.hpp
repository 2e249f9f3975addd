#pragma once
// The fuzzer's bytes as a file: the readers take a path, so each input is
// written to an anonymous in-memory file (memfd) and read back through
// /proc/self/fd/N, with no disk I/O and nothing left behind (or, for HDF5,
// to a named file in /dev/shm).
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

// The same as a named file in /dev/shm (memory; /tmp if there is none),
// removed at exit: for HDF5, which resolves a file's real path and cannot
// for a memfd.
inline std::string as_named_file(const std::uint8_t* data, std::size_t size) {
  static const std::string path = [] {
    const char* dir = ::access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
    static std::string p = std::string(dir) + "/gp_fuzz_input_" + std::to_string(::getpid());
    std::atexit([] { std::remove(p.c_str()); });
    return p;
  }();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  if (std::fclose(f) != 0) std::abort();
  return path;
}

// An exception the reader was not meant to throw for bad input: report it
// and abort, so that libFuzzer records the input as a crash.
[[noreturn]] inline void unexpected(const char* reader, const char* what) {
  std::fprintf(stderr, "%s threw an unexpected exception: %s\n", reader, what);
  std::abort();
}

}  // namespace gp::fuzz
