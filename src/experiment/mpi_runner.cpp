// The MPI master–worker campaign runner (mpi_runner.hpp); without SOFTSHAPE_HAVE_MPI only the
// refusal.
#include "softshape/experiment/mpi_runner.hpp"

#include <chrono>
#include <cstdlib>
#include <fmt/format.h>
#include <string>
#include <thread>

#include "softshape/experiment/campaign.hpp"

#ifdef SOFTSHAPE_HAVE_MPI
#include <mpi.h>
#endif

namespace softshape::experiment {

#ifdef SOFTSHAPE_HAVE_MPI
namespace {
constexpr int kTagWork = 1;    ///< master → worker: one case index (unsigned long long)
constexpr int kTagStop = 2;    ///< master → worker: no more cases of this spec
constexpr int kTagResult = 3;  ///< worker → master: the case's record (JSON text)
}  // namespace

bool mpiBuilt() noexcept {
  return true;
}

Expected<std::unique_ptr<MpiSession>> MpiSession::init() {
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (initialised == 0 && MPI_Init(nullptr, nullptr) != MPI_SUCCESS)
    return Error{"MPI_Init failed"};
  std::unique_ptr<MpiSession> s(new MpiSession());
  MPI_Comm_rank(MPI_COMM_WORLD, &s->rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &s->size_);
  return s;
}

MpiSession::~MpiSession() {
  int finalised = 0;
  MPI_Finalized(&finalised);
  if (finalised == 0) MPI_Finalize();
}

void MpiSession::abort(int code) const {
  MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

std::vector<CaseResult> runCampaignMaster(const MpiSession& session,
                                          const Model& model,
                                          const ExperimentSpec& spec,
                                          const CampaignOptions& options) {
  if (session.size() == 1) {
    CampaignOptions local = options;
    local.keep_logs = false;
    return runCampaign(model, spec, local);
  }
  const std::vector<CaseSpec> all = expandCases(spec);
  std::vector<std::size_t> indices = options.indices;
  if (indices.empty())
    for (std::size_t i = 0; i < all.size(); ++i) indices.push_back(i);
  std::vector<CaseResult> results(indices.size());
  std::vector<std::size_t> slot_of(all.size(), indices.size());
  for (std::size_t k = 0; k < indices.size(); ++k) slot_of[indices[k]] = k;
  std::vector<bool> done(indices.size(), false);
  std::size_t next = 0, active = 0, finished = 0;
  const auto stopping = [&]() { return options.stop_requested && options.stop_requested(); };
  const auto handOut = [&](int worker) {
    if (next < indices.size() && !stopping()) {
      const auto index = static_cast<unsigned long long>(indices[next++]);
      MPI_Send(&index, 1, MPI_UNSIGNED_LONG_LONG, worker, kTagWork, MPI_COMM_WORLD);
      ++active;
    } else {
      const unsigned long long none = 0;
      MPI_Send(&none, 1, MPI_UNSIGNED_LONG_LONG, worker, kTagStop, MPI_COMM_WORLD);
    }
  };
  for (int w = 1; w < session.size(); ++w) handOut(w);
  std::string buffer;
  while (active > 0) {
    // Poll and sleep rather than block in MPI_Probe: Open MPI's blocking calls spin, and a
    // spinning master would take a core from the workers (cases take tens of milliseconds, so a
    // 0.2 ms poll costs under 1 %).
    MPI_Status status;
    for (int flag = 0;;) {
      MPI_Iprobe(MPI_ANY_SOURCE, kTagResult, MPI_COMM_WORLD, &flag, &status);
      if (flag != 0) break;
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
    int count = 0;
    MPI_Get_count(&status, MPI_CHAR, &count);
    buffer.assign(static_cast<std::size_t>(count), '\0');
    MPI_Recv(buffer.data(),
             count,
             MPI_CHAR,
             status.MPI_SOURCE,
             kTagResult,
             MPI_COMM_WORLD,
             MPI_STATUS_IGNORE);
    --active;
    const auto record = nlohmann::json::parse(buffer, nullptr, false);
    const std::size_t index = record.is_object() ? record.value("index", all.size()) : all.size();
    if (index < all.size() && slot_of[index] < indices.size()) {
      const std::size_t k = slot_of[index];
      auto r = caseFromRecord(record, all[index]);
      if (r) {
        results[k] = std::move(*r);
      } else {
        results[k].spec = all[index];
        results[k].status = CaseStatus::kSetupError;
        results[k].message = "MPI: " + r.error().message;
      }
      done[k] = true;
      if (options.on_result) options.on_result(results[k]);
      ++finished;
      if (options.on_progress) options.on_progress(finished, indices.size());
    }
    handOut(status.MPI_SOURCE);
  }
  for (std::size_t k = 0; k < indices.size(); ++k) {
    if (done[k]) continue;
    results[k].spec = all[indices[k]];
    results[k].status = CaseStatus::kNotRun;
    results[k].message = "the campaign was stopped before this case";
  }
  return results;
}

Status runCampaignWorker(const MpiSession& session,
                         const Model& model,
                         const ExperimentSpec& spec) {
  (void)session;
  const std::vector<CaseSpec> all = expandCases(spec);
  for (;;) {
    unsigned long long index = 0;
    MPI_Status status;
    MPI_Recv(&index, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_ANY_TAG, MPI_COMM_WORLD, &status);
    if (status.MPI_TAG == kTagStop) return {};
    CaseResult r;
    if (index < all.size()) {
      r = runCase(model, spec, all[index]);
    } else {
      r.spec.index = static_cast<std::size_t>(index);
      r.status = CaseStatus::kSetupError;
      r.message = fmt::format("MPI: case {} of {}", index, all.size());
    }
    const std::string text = caseRecord(r).dump();
    MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, 0, kTagResult, MPI_COMM_WORLD);
  }
}

#else

bool mpiBuilt() noexcept {
  return false;
}

Expected<std::unique_ptr<MpiSession>> MpiSession::init() {
  return Error{
      "this build has no MPI (configure with Open MPI installed, libopenmpi-dev, and "
      "-DSOFTSHAPE_WITH_MPI=ON)"};
}

MpiSession::~MpiSession() = default;

void MpiSession::abort(int code) const {
  std::exit(code);
}

std::vector<CaseResult> runCampaignMaster(const MpiSession&,
                                          const Model& model,
                                          const ExperimentSpec& spec,
                                          const CampaignOptions& options) {
  return runCampaign(model, spec, options);
}

Status runCampaignWorker(const MpiSession&, const Model&, const ExperimentSpec&) {
  return Error{"this build has no MPI"};
}

#endif

}  // namespace softshape::experiment
