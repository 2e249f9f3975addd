#pragma once
// Checkpoints: one HDF5 file per saved state, laid out as H5MD 1.1 (so H5MD
// readers and OVITO open it) plus a /grainpress group with everything an
// exact restart needs. The layout is documented in schemas/checkpoint.md.
//
// A restored System equals the written one array for array and bit for bit
// (particles in the same order, bond rows, contact list and its reference,
// clock, model), so a resumed run continues with the very same bits as one
// never interrupted. Files are written to "<path>.tmp", flushed, fsync'ed and
// renamed, so `path` is either the old file or the complete new one. Every
// dataset carries HDF5's Fletcher32 checksum and the file a content checksum
// over all it restores; a damaged or truncated file throws CheckpointError,
// never crashes.
//
// HDF5 (serial) is not thread-safe: write and read checkpoints from one thread.
#include <cstdint>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/integrate/deformation.hpp"
#include "core/state/system.hpp"

namespace gp::checkpoint {

class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What the campaign runner saves beside the System.
struct CheckpointExtra {
  std::string job_params;       // the job's canonical parameters (JSON), to check a resume is the same job
  Deformation deformation;      // the strain schedule and its position (reference box, flips)
  std::string rng_state;        // random generator state as text (e.g. operator<< of std::mt19937_64); no NUL bytes
  double max_bond_strain = 0.0; // issue 7: running max over the history of |bond strain|
  std::map<std::string, double> values;  // anything else by name (targets reached, ...)
};

struct Checkpoint {
  System system;
  CheckpointExtra extra;
};

// Throws CheckpointError (with the path and HDF5's message) on any failure;
// on failure `path` is untouched and no "<path>.tmp" is left behind.
void write_checkpoint(const std::filesystem::path& path, const System& s, const CheckpointExtra& extra);
// Throws CheckpointError if the file is missing, truncated, corrupted
// (Fletcher32 or content checksum), or inconsistent.
Checkpoint read_checkpoint(const std::filesystem::path& path);

}  // namespace gp::checkpoint
