#pragma once
// One run per results database and per work directory (issue 25).
//
// Decisions:
//  - A lock is flock(2) on a lock file beside what it guards
//    ("<db>.lock", "<workdir>/run.lock"), taken without waiting: a second
//    `grainpress run` refuses at once, naming the holder. The kernel drops
//    the lock when its holder dies, so a kill never leaves a stale lock on a
//    local file system (on NFS, Linux emulates flock with POSIX locks held
//    by the server; a client that vanishes is released by its lease).
//  - The holder writes "pid P on host H since T" into the file, for the
//    refusal message only: who holds the lock is decided by the kernel, never
//    by the text (a file left by a dead holder is simply taken over). The
//    file stays when the run ends: removing it would let a third process
//    lock a new inode while a second still waits on the old one.
//  - Commands that only read (status, query, export) take no lock, so they
//    work while a run holds it. Under mpirun only rank 0 takes it.
#include <stdexcept>
#include <string>

namespace gp::store {

class RunLock {
 public:
  // Takes the lock on `lock_file` (creating it) or throws LockHeld;
  // `guards` names what is locked, for the message ("the results database X").
  RunLock(const std::string& lock_file, const std::string& guards);
  ~RunLock();
  RunLock(const RunLock&) = delete;
  RunLock& operator=(const RunLock&) = delete;
  RunLock(RunLock&& o) noexcept : fd_(o.fd_), path_(std::move(o.path_)) { o.fd_ = -1; }

  const std::string& path() const { return path_; }
  // "pid P on host H since T", as this process wrote it.
  static std::string holder_text();

 private:
  int fd_ = -1;
  std::string path_;
};

class LockHeld : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace gp::store
