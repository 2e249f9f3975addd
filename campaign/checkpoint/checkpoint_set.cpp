#include "campaign/checkpoint/checkpoint_set.hpp"

#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <limits>

namespace gp::checkpoint {

namespace {
constexpr int step_digits = 12;  // zero padding of the step in file names: names sort by step
constexpr const char* suffix = ".h5";
}  // namespace

CheckpointSet::CheckpointSet(std::filesystem::path dir, std::string job_id)
    : dir_(std::move(dir)), job_id_(std::move(job_id)) {
  if (job_id_.empty() || job_id_.find_first_not_of(
                             "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_-") != std::string::npos)
    throw std::invalid_argument("checkpoint set: job id '" + job_id_ + "' must be letters, digits, '_' or '-'");
  std::filesystem::create_directories(dir_);
}

std::filesystem::path CheckpointSet::path_for(std::int64_t step) const {
  if (step < 0) throw std::invalid_argument("checkpoint set: negative step");
  char buf[32];
  std::snprintf(buf, sizeof buf, "%0*lld", step_digits, static_cast<long long>(step));
  return dir_ / (job_id_ + "." + buf + suffix);
}

std::filesystem::path CheckpointSet::write(const System& s, const CheckpointExtra& extra) const {
  const auto p = path_for(s.step);
  write_checkpoint(p, s, extra);
  return p;
}

std::vector<CheckpointSet::Entry> CheckpointSet::list() const {
  std::vector<Entry> out;
  const std::string prefix = job_id_ + ".";
  for (const auto& e : std::filesystem::directory_iterator(dir_)) {
    if (!e.is_regular_file()) continue;
    const std::string name = e.path().filename().string();
    if (name.size() <= prefix.size() + 3 || name.compare(0, prefix.size(), prefix) != 0 || !name.ends_with(suffix))
      continue;
    const std::string digits = name.substr(prefix.size(), name.size() - prefix.size() - 3);
    if (digits.empty() || digits.find_first_not_of("0123456789") != std::string::npos) continue;
    out.push_back({std::stoll(digits), e.path()});
  }
  std::sort(out.begin(), out.end(), [](const Entry& a, const Entry& b) { return a.step > b.step; });
  return out;
}

CheckpointSet::Latest CheckpointSet::latest_good(const std::function<bool(const Checkpoint&)>& accept) const {
  Latest r;
  for (const Entry& e : list()) {
    try {
      Checkpoint c = read_checkpoint(e.path);
      if (c.system.step != e.step)
        throw CheckpointError("checkpoint '" + e.path.string() + "': holds step " + std::to_string(c.system.step) +
                              ", its name says " + std::to_string(e.step));
      if (accept && !accept(c)) continue;
      r.checkpoint = std::move(c);
      r.path = e.path;
      r.step = e.step;
      return r;
    } catch (const CheckpointError& err) {
      r.rejected.push_back({e.path, err.what()});
    }
  }
  return r;
}

namespace {

// A temporary of a checkpoint write that no process is finishing:
//  - "<name>.h5.tmp", the name of earlier versions (and of the kill hook of
//    campaign/run/jobs.cpp): always;
//  - "<name>.h5.tmp.<host>.<pid>" of this host: when that pid is this
//    process (checkpoints are written from one thread, and prune is called
//    after a write returned) or no live process;
//  - of another host, whose processes cannot be asked, or a live pid (which
//    may be a reused one): when unmodified for stale_age. A write streams
//    its bytes and then syncs and renames, so a live one is modified seconds
//    before it is gone.
constexpr auto stale_age = std::chrono::hours(1);

bool stale_temporary(const std::filesystem::path& p, const std::string& name) {
  if (name.ends_with(".h5.tmp")) return true;
  const std::size_t at = name.find(".h5.tmp.");
  if (at == std::string::npos) return false;
  const std::string rest = name.substr(at + 8);  // <host>.<pid>
  const std::size_t dot = rest.rfind('.');
  if (dot == std::string::npos || dot + 1 == rest.size() ||
      rest.find_first_not_of("0123456789", dot + 1) != std::string::npos)
    return false;  // not a name write_checkpoint makes
  const std::string host = rest.substr(0, dot);
  const long long pid = std::stoll(rest.substr(dot + 1));
  const std::string mine = temporary_path("x").string();  // x.tmp.<host>.<pid>
  const std::string my_host = mine.substr(6, mine.rfind('.') - 6);
  if (host == my_host && pid > 0 && pid <= std::numeric_limits<pid_t>::max()) {
    if (pid_t(pid) == ::getpid()) return true;
    if (::kill(pid_t(pid), 0) != 0 && errno == ESRCH) return true;
  }
  std::error_code ec;
  const auto t = std::filesystem::last_write_time(p, ec);
  return !ec && std::filesystem::file_time_type::clock::now() - t > stale_age;
}

}  // namespace

std::vector<std::filesystem::path> CheckpointSet::prune(std::size_t keep) const {
  std::vector<std::filesystem::path> removed;
  const auto all = list();
  for (std::size_t k = keep; k < all.size(); ++k)
    if (std::filesystem::remove(all[k].path)) removed.push_back(all[k].path);
  // leftovers of writes killed half-way
  const std::string prefix = job_id_ + ".";
  for (const auto& e : std::filesystem::directory_iterator(dir_)) {
    const std::string name = e.path().filename().string();
    if (name.compare(0, prefix.size(), prefix) == 0 && stale_temporary(e.path(), name) &&
        std::filesystem::remove(e.path()))
      removed.push_back(e.path());
  }
  return removed;
}

}  // namespace gp::checkpoint
