#pragma once
// The campaign runner over MPI (docs/scaling.md): rank 0 is the master, which hands out case
// indices one at a time (a master–worker queue: cases differ in cost by orders of magnitude) and
// gathers every case's record (campaign.hpp); ranks 1… run the cases they are sent. Built when
// CMake finds MPI (option SOFTSHAPE_WITH_MPI); without it mpiBuilt() is false and MpiSession::init
// returns an error saying so.

#include <memory>
#include <vector>

#include "softshape/core/expected.hpp"
#include "softshape/experiment/runner.hpp"
#include "softshape/experiment/spec.hpp"
#include "softshape/model/model.hpp"

namespace softshape::experiment {

/// True when this build has the MPI runner.
[[nodiscard]] bool mpiBuilt() noexcept;

/// MPI_Init … MPI_Finalize of one process of an MPI job.
class MpiSession {
 public:
  /// Initialises MPI (once per process). Error when the build has no MPI.
  [[nodiscard]] static Expected<std::unique_ptr<MpiSession>> init();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  MpiSession(MpiSession&&) = delete;
  MpiSession& operator=(MpiSession&&) = delete;
  ~MpiSession();  ///< MPI_Finalize
  [[nodiscard]] int rank() const noexcept { return rank_; }
  [[nodiscard]] int size() const noexcept { return size_; }
  /// MPI_Abort of the whole job with `code` (a rank that cannot go on).
  [[noreturn]] void abort(int code) const;

 private:
  MpiSession() = default;
  int rank_{0};
  int size_{1};
};

/// Rank 0: runs the cases of `options.indices` (all when empty) on the workers (on rank 0 itself
/// when the job has one rank) and returns their results in that order (without logs: the
/// records carry the metrics). `options.on_result` and `on_progress` are called on rank 0;
/// `stop_requested` stops handing out cases (the rest are kNotRun).
[[nodiscard]] std::vector<CaseResult> runCampaignMaster(const MpiSession& session,
                                                        const Model& model,
                                                        const ExperimentSpec& spec,
                                                        const CampaignOptions& options);

/// Ranks 1…: runs the cases rank 0 sends until it says stop (one call per spec of the job).
Status runCampaignWorker(const MpiSession& session, const Model& model, const ExperimentSpec& spec);

}  // namespace softshape::experiment
