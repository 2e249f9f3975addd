#include "campaign/run/rank_group.hpp"

#include <time.h>

#include <algorithm>
#include <vector>

namespace gp::run {

namespace {

// A request completed without spinning a core (as mpi_link.cpp waits for a
// message): MPI_Test, then a sleep doubling from 10 us up to 2 ms.
void wait_quietly(MPI_Request& r) {
  constexpr long first_ns = 10'000, longest_ns = 2'000'000;
  long pause_ns = first_ns;
  for (;;) {
    int done = 0;
    MPI_Test(&r, &done, MPI_STATUS_IGNORE);
    if (done) return;
    const timespec ts{0, pause_ns};
    ::nanosleep(&ts, nullptr);
    pause_ns = std::min(2 * pause_ns, longest_ns);
  }
}

void bcast_quietly(void* data, int n, MPI_Datatype type, int root, MPI_Comm comm) {
  MPI_Request r;
  MPI_Ibcast(data, n, type, root, comm, &r);
  wait_quietly(r);
}

std::string bcast_string(std::string s, int root, MPI_Comm comm) {
  int n = int(s.size());
  bcast_quietly(&n, 1, MPI_INT, root, comm);
  s.resize(std::size_t(n));
  if (n > 0) bcast_quietly(s.data(), n, MPI_CHAR, root, comm);
  return s;
}

}  // namespace

RankGroup::RankGroup(int k) {
  int world = 0;
  MPI_Comm_rank(MPI_COMM_WORLD, &world);
  index_ = world / k;
  MPI_Comm_split(MPI_COMM_WORLD, index_, world, &comm_);
  MPI_Comm_rank(comm_, &rank_);
  MPI_Comm_size(comm_, &size_);
  backend_ = std::make_unique<DomainBackend>(comm_);  // the grid chosen for each call from the box
}

RankGroup::~RankGroup() {
  backend_.reset();
  if (comm_ != MPI_COMM_NULL) MPI_Comm_free(&comm_);
}

std::string RankGroup::first_error(const std::string& mine) const {
  int first = mine.empty() ? size_ : rank_;
  MPI_Request r;
  MPI_Iallreduce(MPI_IN_PLACE, &first, 1, MPI_INT, MPI_MIN, comm_, &r);
  wait_quietly(r);
  if (first == size_) return {};
  return bcast_string(rank_ == first ? mine : std::string(), first, comm_);
}

int RankGroup::leader_says(int value) const {
  bcast_quietly(&value, 1, MPI_INT, 0, comm_);
  return value;
}

void RankGroup::sum(std::vector<std::uint64_t>& v) const {
  MPI_Allreduce(MPI_IN_PLACE, v.data(), int(v.size()), MPI_UINT64_T, MPI_SUM, comm_);
}

void RankGroup::announce(const std::string& job_id) const { bcast_string(job_id, 0, comm_); }
std::string RankGroup::next_job() const { return bcast_string({}, 0, comm_); }

int agree_exit_status(int rc) {
  bcast_quietly(&rc, 1, MPI_INT, 0, MPI_COMM_WORLD);
  return rc;
}

void run_group_member(const campaign::CampaignSpec& c, const campaign::Plan& plan, const std::filesystem::path& workdir,
                      const RankGroup& g, int world_rank) {
  NullSink sink;
  JobContext ctx{&c, &plan, workdir, &sink, nullptr, world_rank, &g};
  const volatile std::sig_atomic_t never = 0;  // the leader's signal is what stops the group (leader_says)
  ctx.stop = &never;
  for (;;) {
    const std::string id = g.next_job();
    if (id.empty()) return;
    // the leader announces only compactions it knows: the same plan here
    if (const campaign::PlannedJob* j = plan.find(id)) run_job(ctx, *j);
  }
}

}  // namespace gp::run
