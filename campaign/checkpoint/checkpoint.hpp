#pragma once
// Checkpoints: one HDF5 file per saved state, laid out as H5MD 1.1 plus a
// /grainpress group with everything an exact restart needs. The layout is
// documented in schemas/checkpoint.md.
//
// Format 2 (issue 23): the H5MD part is what a standard reader expects (h5py,
// MDAnalysis given convert_units=False: tests/python/test_standard_readers.py):
// rows in id order, positions relative to the box origin (H5MD 1.1's box has
// no origin), step and time shared by hard links, the author from the passwd
// entry when $USER is unset, the creator version gp::version_string(). The
// exact restart does not go through that view: x - lo is not exactly
// invertible, so /grainpress/particles keeps the positions as they are and the
// memory order as a permutation of the rows (28 bytes a particle); the other
// particle arrays are exact in any order and come from the H5MD rows. Format-1
// files (rows in memory order, origin included) are still read.
//
// A restored System equals the written one array for array and bit for bit
// (particles in the same order, bond rows, contact list and its reference,
// clock, model), so a resumed run continues with the very same bits as one
// never interrupted. Every dataset carries HDF5's Fletcher32 checksum and
// the file a content checksum over all it restores; a damaged or truncated
// file throws CheckpointError, never crashes.
//
// Writing (issue 25): HDF5 builds the file in memory (its core driver; the
// price is one copy of the file in memory while it is written), then the
// bytes go to the temporary "<path>.tmp.<host>.<pid>" (one per process, so
// two processes never write the same temporary), which is fsync'ed and
// renamed over `path`, and the directory fsync'ed: `path` is either the old
// file or the complete new one. HDF5 itself never writes to the disk, so a
// full disk or an I/O error is one write(2) failing: CheckpointError naming
// the path and the cause ("disk full (No space left on device)"), the
// temporary removed, every HDF5 identifier closed (HDF5 1.10 crashes in its
// exit handler on a file whose flush failed, which this avoids).
//
// HDF5 (serial) is not thread-safe: write and read checkpoints from one thread.
#include <cstdint>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/integrate/deformation.hpp"
#include "core/system/system.hpp"

namespace gp::checkpoint {

class CheckpointError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// What the campaign runner saves beside the System.
struct CheckpointExtra {
  std::string job_params;   // the job's canonical parameter string (campaign/spec/canonical.cpp; not JSON), to check a
                            // resume is the same job
  Deformation deformation;  // the strain schedule and its position (reference box, flips)
  std::string rng_state;    // random generator state as text (e.g. operator<< of std::mt19937_64); no NUL bytes
  double max_bond_strain = 0.0;          // issue 7: running max over the history of |bond strain|
  std::map<std::string, double> values;  // anything else by name (targets reached, ...)
};

struct Checkpoint {
  System system;
  CheckpointExtra extra;
};

// Throws CheckpointError (with the path and HDF5's message or the system's
// error) on any failure; on failure `path` is untouched and no temporary is
// left behind.
void write_checkpoint(const std::filesystem::path& path, const System& s, const CheckpointExtra& extra);
// Throws CheckpointError if the file is missing, truncated, corrupted
// (Fletcher32 or content checksum), or inconsistent.
Checkpoint read_checkpoint(const std::filesystem::path& path);

// The temporary write_checkpoint writes `path` to: "<path>.tmp.<host>.<pid>",
// the host name with every character but letters, digits and '-' made '_'.
std::filesystem::path temporary_path(const std::filesystem::path& path);

}  // namespace gp::checkpoint
