#ifndef HOSMID_EXPERIMENTS_SUPPORT_TRIALS_H_
#define HOSMID_EXPERIMENTS_SUPPORT_TRIALS_H_

// Trials: the unit of work of every experiment — trial i → a result that serializes to
// JSON — dealt to the ranks of an MPI job (experiments/support/cluster.h) and to the
// threads of each rank, gathered on rank 0, written one file per trial as they finish
// (for --resume), and handed back on every rank in trial order.
//
//   std::vector<Outcome> outcomes = RunTrials<Outcome>(common, "outcomes", "differentiations",
//       combos.size(), [&](std::size_t i) { … return outcome; }, OutcomeToJson, OutcomeFromJson);
//
// Determinism: a trial depends only on its index (its seed is base_seed + the seed index
// it was given, never a shared RNG), and every result — computed here, on another rank,
// or read back by --resume — passes through the same JSON text before the experiment
// sees it. Doubles are printed with the shortest representation that reads back to the
// same bits (nlohmann::json), non-finite ones as "nan", "inf", "-inf"; so results are
// identical whatever the number of ranks and threads, and whether resumed or not.
//
// Dealing: the trials still to run are dealt round-robin over the ranks (rank r takes
// the r-th, (r + N)-th, … of them) and dynamically over each rank's threads. Workers
// compute; the rank's main thread sends each finished result to rank 0, which writes
// <out>/trials/<stage>.<hash>.<index>.json atomically (write + rename) and counts all
// ranks' trials for the progress line. <hash> covers the experiment, the stage, the trial
// count, every option but --out/--threads/--resume/--progress, and the git revision, so a
// file is only ever reused by the same configuration. Only rank 0 touches the files.
//
// --resume: rank 0 reads the trial files of this configuration that exist; only the
// missing trials run. Without --resume the trials folder is emptied at the start
// (FinishCommonOptions).
//
// Test hook: HOSMID_EXPERIMENT_KILL_AFTER_TRIALS=k makes rank 0 kill itself (SIGKILL)
// right after writing its k-th newly computed trial file — an interrupted run.

#include <cstddef>
#include <filesystem>
#include <functional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/parameters.h"
#include "experiments/support/experiment.h"

namespace hosmid::experiments {

/// The compact JSON text of a trial result: non-finite numbers become "nan", "inf", "-inf".
std::string EncodeTrialJson(const nlohmann::json& json);
/// A number of a trial result: a JSON number, or "nan", "inf", "-inf" (EncodeTrialJson).
/// Throws std::invalid_argument otherwise.
double TrialDouble(const nlohmann::json& json);
std::vector<double> TrialDoubles(const nlohmann::json& json);
/// [h, Jy, Jz, k1..k4] as a 7-element array, and back.
nlohmann::json ParameterVectorJson(const ParameterVector& v);
ParameterVector ParameterVectorFromJson(const nlohmann::json& json);
/// Every set parameter by name (kAllParameterNames, friction_velocity), and back.
nlohmann::json ParametersTrialJson(const Parameters& p);
Parameters ParametersFromTrialJson(const nlohmann::json& json);

/// The file of trial `index` of `stage` under the configuration hash `hash`.
std::filesystem::path TrialFilePath(const CommonOptions& common, std::string_view stage,
                                    std::string_view hash, std::size_t index);
/// The hash of a stage's trials (see above), 16 hex digits.
std::string StageHash(const CommonOptions& common, std::string_view stage, std::size_t count);

/// The engine of RunTrials: body(i) returns trial i's EncodeTrialJson text; returns every
/// trial's text, in order, on every rank. `stage` names the trial files (letters,
/// digits, '-', '_'), `label` the progress line.
std::vector<std::string> RunSerializedTrials(const CommonOptions& common, std::string_view stage,
                                             std::string_view label, std::size_t count,
                                             const std::function<std::string(std::size_t)>& body);

/// Runs trials 0 … count−1 (see above) and returns their results, in order, on every
/// rank. `body` may run on any thread of any rank and must only read shared data.
/// from_json(to_json(r)) must give back what the experiment reads of r.
template <class Result>
std::vector<Result> RunTrials(const CommonOptions& common, std::string_view stage,
                              std::string_view label, std::size_t count,
                              const std::function<Result(std::size_t)>& body,
                              const std::function<nlohmann::json(const Result&)>& to_json,
                              const std::function<Result(const nlohmann::json&)>& from_json) {
  const std::vector<std::string> texts = RunSerializedTrials(
      common, stage, label, count,
      [&](std::size_t i) { return EncodeTrialJson(to_json(body(i))); });
  std::vector<Result> results;
  results.reserve(texts.size());
  for (const std::string& text : texts) results.push_back(from_json(nlohmann::json::parse(text)));
  return results;
}

}  // namespace hosmid::experiments

#endif  // HOSMID_EXPERIMENTS_SUPPORT_TRIALS_H_
