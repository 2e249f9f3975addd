#pragma once
// The checkpoints of one job: where they go, which one to resume from, and
// how many to keep. A resume tries the newest file first and falls back to
// older ones when it is damaged (a kill mid-write leaves only a temporary,
// but a disk or a copy can still damage a finished file).
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "campaign/checkpoint/checkpoint.hpp"

namespace gp::checkpoint {

// The checkpoints of one job in one directory, named "<job_id>.<step>.h5"
// with the step zero-padded, so names sort by step.
class CheckpointSet {
 public:
  CheckpointSet(std::filesystem::path dir, std::string job_id);  // creates dir if needed

  struct Entry {
    std::int64_t step;
    std::filesystem::path path;
  };
  struct Rejected {
    std::filesystem::path path;
    std::string reason;  // the CheckpointError message
  };
  struct Latest {
    std::optional<Checkpoint> checkpoint;  // empty if no file could be read
    std::filesystem::path path;            // the file it came from
    std::int64_t step = -1;
    std::vector<Rejected> rejected;  // newer files that failed to read: log a warning for each
    bool found() const { return checkpoint.has_value(); }
  };

  std::filesystem::path path_for(std::int64_t step) const;
  // Writes the checkpoint of s.step; returns its path.
  std::filesystem::path write(const System& s, const CheckpointExtra& extra) const;
  std::vector<Entry> list() const;  // newest first
  // The newest file that reads back (and that `accept` accepts, if given:
  // e.g. issue 7's "running max below my eps_p"); damaged newer files are
  // reported in `rejected`, files `accept` turns down are skipped silently.
  Latest latest_good(const std::function<bool(const Checkpoint&)>& accept = {}) const;
  // Keeps the newest `keep` files, deletes older ones and the stale
  // temporaries of the job (see checkpoint_set.cpp for which are stale: never
  // one a live process on this host may still be writing); returns what it
  // deleted. Call it after a successful write.
  std::vector<std::filesystem::path> prune(std::size_t keep) const;

  const std::filesystem::path& dir() const { return dir_; }
  const std::string& job_id() const { return job_id_; }

 private:
  std::filesystem::path dir_;
  std::string job_id_;
};

}  // namespace gp::checkpoint
