// The LAMMPS data reader on any bytes: it returns a System or throws
// DataFileError, and nothing else (no other exception, no crash, no
// sanitizer report, no input that takes seconds or gigabytes).
#include <cstdint>
#include <exception>

#include "core/io/lammps_data.hpp"
#include "core/system/system.hpp"
#include "tests/fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = gp::fuzz::as_file(data, size);
  try {
    const gp::System s = gp::read_lammps_data(path);
    (void)s;
  } catch (const gp::DataFileError&) {
  } catch (const std::exception& e) {
    gp::fuzz::unexpected("read_lammps_data", e.what());
  }
  return 0;
}
