#pragma once
// A group of ranks that runs one job together (`grainpress run
// --ranks-per-job K`, K > 1): the world split into size/K groups of K
// consecutive ranks (MPI_Comm_split), each group's lowest rank its leader.
// The leader talks to the coordinator and alone writes files and ships
// rows; every rank of the group steps the compaction through the domain
// decomposition on the group's communicator (domain/decomposition.hpp).
// Decisions: top of runner.hpp ("MPI").
#include <mpi.h>

#include <memory>
#include <string>

#include "campaign/run/jobs.hpp"
#include "domain/decomposition.hpp"

namespace gp::run {

class RankGroup final : public JobGroup {
 public:
  // Collective over MPI_COMM_WORLD: splits it into groups of `k` ranks.
  explicit RankGroup(int k);
  ~RankGroup() override;
  RankGroup(const RankGroup&) = delete;
  RankGroup& operator=(const RankGroup&) = delete;

  const Backend& backend() const override { return *backend_; }
  bool leader() const override { return rank_ == 0; }
  std::string first_error(const std::string& mine) const override;
  int leader_says(int value) const override;

  // The leader hands a compaction's id to its group (empty: no more jobs);
  // the others wait for it without spinning a core.
  void announce(const std::string& job_id) const;
  std::string next_job() const;

  int index() const { return index_; }  // which group: world rank / k
  int rank() const override { return rank_; }
  int size() const override { return size_; }
  void sum(std::vector<std::uint64_t>& v) const override;

 private:
  MPI_Comm comm_ = MPI_COMM_NULL;
  int rank_ = 0, size_ = 1, index_ = 0;
  std::unique_ptr<DomainBackend> backend_;
};

// The whole world waits here for rank 0's status without spinning a core
// (MPI_Ibcast tested between sleeps); every rank returns it.
int agree_exit_status(int rc);

// Ranks of a group other than its leader: run the compactions their leader
// announces, in step with it, storing nothing (jobs.hpp, JobGroup).
void run_group_member(const campaign::CampaignSpec& c, const campaign::Plan& plan, const std::filesystem::path& workdir,
                      const RankGroup& g, int world_rank);

}  // namespace gp::run
