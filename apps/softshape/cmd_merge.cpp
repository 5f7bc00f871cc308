// `softshape merge`: the folders of a campaign's shards (experiment --shard i/N) → the folder one
// unsharded run writes (the same tables byte for byte; docs/scaling.md).
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fmt/format.h>
#include <memory>
#include <string>
#include <vector>

#include "softshape/experiment/campaign.hpp"
#include "softshape/experiment/report.hpp"

#include "cli_common.hpp"
#include "commands.hpp"

namespace softshape::cli {
namespace {

struct MergeArgs {
  std::vector<std::string> dirs;
  std::string out;
  bool force{false};
};

int fail(const std::string& message, int status = kExitUsage) {
  std::fprintf(stderr, "softshape merge: %s\n", message.c_str());
  return status;
}

/// The campaign folders under `dir`: itself when it holds campaign.json, else every folder below
/// it that does (a shard's --out root), in path order.
std::vector<std::string> campaignFolders(const std::string& dir) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (fs::exists(fs::path(dir) / "campaign.json", ec)) return {dir};
  std::vector<std::string> found;
  for (auto it = fs::recursive_directory_iterator(dir, ec);
       !ec && it != fs::recursive_directory_iterator();
       it.increment(ec)) {
    if (it->is_directory(ec) && fs::exists(it->path() / "campaign.json", ec))
      found.push_back(it->path().string());
  }
  std::sort(found.begin(), found.end());
  return found;
}

int runMerge(const MergeArgs& a) {
  namespace ex = softshape::experiment;
  std::vector<std::string> folders;
  for (const auto& d : a.dirs) {
    std::error_code ec;
    if (!std::filesystem::is_directory(d, ec))
      return fail(fmt::format("{}: not a folder: expected a shard's experiment folder", d));
    const auto found = campaignFolders(d);
    if (found.empty())
      return fail(fmt::format(
          "{}: no campaign.json in it or below: expected the folder of `softshape experiment "
          "--shard i/N` (or its --out)",
          d));
    folders.insert(folders.end(), found.begin(), found.end());
  }
  if (auto s = ex::checkReportFolder(a.out, a.force); !s) return fail(s.message());
  auto merged = ex::mergeCampaignFolders(folders);
  if (!merged) return fail(merged.error().message);
  auto model = loadModel(merged->spec.robot);
  if (!model) return fail(merged->spec.source + ": robot: " + model.error().message);
  auto table = ex::makeExperimentTable(*model, merged->spec, merged->results);
  if (!table) return fail(table.error().message);
  ex::ReportFiles files;
  files.logs = false;  // the shards' folders keep their logs
  files.replace = a.force;
  const nlohmann::json meta =
      ex::campaignMeta(merged->spec, merged->source, ex::Shard{0, 1}, merged->results.size());
  files.extra = ex::campaignFiles(*model, merged->spec, merged->results, meta);
  if (auto s =
          ex::writeExperimentReport(a.out, *model, merged->spec, merged->results, *table, files);
      !s)
    return fail(s.message(), kExitWriteFailed);
  std::size_t failed = 0;
  for (const auto& r : merged->results) failed += r.ok() ? 0u : 1u;
  std::printf("softshape merge: %zu folders, campaign %s: %zu cases (%zu failed) -> %s\n",
              folders.size(),
              merged->fingerprint.c_str(),
              merged->results.size(),
              failed,
              a.out.c_str());
  return kExitOk;
}

void addMergeCommand(CLI::App& app, int& exit_code) {
  auto args = std::make_shared<MergeArgs>();
  auto* cmd = app.add_subcommand(
      "merge", "Join the folders of a campaign's shards (experiment --shard i/N) into one");
  cmd->add_option("dirs",
                  args->dirs,
                  "shard folders (each with campaign.json and cases.jsonl) or folders above them")
      ->required();
  cmd->add_option("--out", args->out, "the merged experiment folder")->required();
  cmd->add_flag("--force", args->force, "replace an existing --out folder");
  cmd->callback([args, &exit_code]() { exit_code = runMerge(*args); });
}

const SubcommandRegistrar kRegistrar{32, addMergeCommand};

}  // namespace
}  // namespace softshape::cli
