#include "campaign/run/state_files.hpp"

#include <unistd.h>

#include <cstdio>

namespace gp::run {

namespace fs = std::filesystem;
using checkpoint::CheckpointExtra;

double extra_value(const CheckpointExtra& x, const char* key, double fallback) {
  auto it = x.values.find(key);
  return it == x.values.end() ? fallback : it->second;
}

std::string target_key(double t) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "target_written:%.17g", t);
  return buf;
}

void write_replacing(const JobContext& ctx, const fs::path& path, const System& s, const CheckpointExtra& x) {
  fs::create_directories(path.parent_path());
  const fs::path own = path.string() + ".r" + std::to_string(ctx.rank) + "p" + std::to_string(getpid()) + ".part";
  checkpoint::write_checkpoint(own, s, x);
  fs::rename(own, path);
}

}  // namespace gp::run
