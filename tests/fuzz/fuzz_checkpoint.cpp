// The checkpoint reader on any bytes: it returns a Checkpoint or throws
// CheckpointError, and nothing else. With GP_FUZZ_WRITE_SEED=PATH the
// target writes a small valid checkpoint there and exits (the seed corpus:
// tests/fuzz/run.sh makes it, since checkpoints are binary and not kept in
// the repository).
//
// Leak detection is off for this target (run.sh): HDF5 1.10 leaks a few
// hundred bytes inside H5Lexists on some damaged files (its metadata cache,
// H5C_protect), which no caller can free; regressions/checkpoint/
// hdf5_leak_in_h5lexists.h5 is one.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <vector>

#include "campaign/checkpoint/checkpoint.hpp"
#include "tests/fuzz/fuzz_input.hpp"

namespace {

// The seed's bytes depend on nothing of the machine (the writer stores no
// object times; the author is fixed here), so the fixed-seed mutations of
// run.sh try the same inputs everywhere: CI runs a prefix of a local run.
void write_seed(const char* path) {
  setenv("USER", "fuzz", 1);
  gp::System s;
  s.box.lo = {0, 0, 0};
  s.box.lx = s.box.ly = s.box.lz = 4;
  s.particles.resize(3);
  for (std::size_t i = 0; i < 3; ++i) {
    s.particles.id[i] = std::int64_t(i + 1);
    s.particles.type[i] = 1;
    s.particles.grain[i] = 1;
    s.particles.x[i] = {0.5 + double(i), 0.5, 0.5};
  }
  const std::vector<gp::BondPair> pairs = {{0, 1, 1.0, 0.0, false}, {1, 2, 1.0, 0.0, false}};
  s.bonds = gp::Bonds::from_pairs(3, pairs);
  gp::checkpoint::CheckpointExtra extra;
  extra.job_params = "{\"seed\":1}";
  extra.values["phi"] = 0.5;
  gp::checkpoint::write_checkpoint(path, s, extra);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  if (const char* seed = std::getenv("GP_FUZZ_WRITE_SEED")) {
    write_seed(seed);
    std::exit(0);
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string path = gp::fuzz::as_named_file(data, size);
  try {
    const gp::checkpoint::Checkpoint c = gp::checkpoint::read_checkpoint(path);
    (void)c;
  } catch (const gp::checkpoint::CheckpointError& e) {
    if (std::getenv("GP_FUZZ_VERBOSE")) std::fprintf(stderr, "%s\n", e.what());
  } catch (const std::exception& e) {
    gp::fuzz::unexpected("read_checkpoint", e.what());
  }
  std::remove(path.c_str());
  return 0;
}
