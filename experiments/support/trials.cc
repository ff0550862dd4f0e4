#include "experiments/support/trials.h"

#include <cctype>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <fstream>
#include <iostream>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>
#include <utility>

#include <fmt/format.h>

#include "core/check.h"
#include "core/recording.h"
#include "experiments/support/cluster.h"

namespace hosmid::experiments {
namespace {

constexpr int kTrialTag = 1;  // a rank's finished trial: "<index>\n<text>"

void EncodeNonFinite(nlohmann::json* json) {
  if (json->is_number_float()) {
    const double v = json->get<double>();
    if (std::isnan(v)) {
      *json = "nan";
    } else if (std::isinf(v)) {
      *json = v > 0 ? "inf" : "-inf";
    }
  } else if (json->is_structured()) {
    for (nlohmann::json& element : *json) EncodeNonFinite(&element);
  }
}

// FNV-1a, 64 bits.
std::uint64_t Fnv1a(std::string_view text) {
  std::uint64_t hash = 14695981039346656037ull;
  for (const char c : text) {
    hash ^= static_cast<unsigned char>(c);
    hash *= 1099511628211ull;
  }
  return hash;
}

// The trial's result text from its file, if the file exists and belongs to this stage,
// hash and index; empty otherwise (with a warning when the file is unreadable).
std::string ReadTrialFile(const std::filesystem::path& path, std::string_view stage,
                          std::string_view hash, std::size_t index) {
  std::error_code error;
  if (!std::filesystem::is_regular_file(path, error)) return {};
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  try {
    const nlohmann::json file = nlohmann::json::parse(text.str());
    if (file.at("stage").get<std::string>() == stage && file.at("hash").get<std::string>() == hash &&
        file.at("trial").get<std::size_t>() == index) {
      return file.at("result").dump();
    }
  } catch (const std::exception& e) {
    std::cerr << fmt::format("warning: ignoring trial file {}: {}\n", path.string(), e.what());
  }
  return {};
}

// HOSMID_EXPERIMENT_KILL_AFTER_TRIALS (trials.h): the number of trial files after which
// rank 0 kills itself; 0 = never.
std::size_t KillAfterTrials() {
  const char* text = std::getenv("HOSMID_EXPERIMENT_KILL_AFTER_TRIALS");
  if (text == nullptr || *text == '\0') return 0;
  return static_cast<std::size_t>(std::strtoull(text, nullptr, 10));
}

// Finished trials of this rank's workers, handed to its main thread.
struct Mailbox {
  std::mutex mutex;
  std::condition_variable ready;
  std::vector<std::pair<std::size_t, std::string>> finished;
  bool workers_done = false;
  std::exception_ptr error;
};

}  // namespace

std::string EncodeTrialJson(const nlohmann::json& json) {
  nlohmann::json copy = json;
  EncodeNonFinite(&copy);
  return copy.dump();
}

double TrialDouble(const nlohmann::json& json) {
  if (json.is_number()) return json.get<double>();
  if (json.is_string()) {
    const std::string& s = json.get_ref<const std::string&>();
    if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
    if (s == "inf") return std::numeric_limits<double>::infinity();
    if (s == "-inf") return -std::numeric_limits<double>::infinity();
  }
  throw std::invalid_argument("trial result: expected a number, got " + json.dump());
}

std::vector<double> TrialDoubles(const nlohmann::json& json) {
  std::vector<double> values;
  values.reserve(json.size());
  for (const nlohmann::json& v : json) values.push_back(TrialDouble(v));
  return values;
}

nlohmann::json ParameterVectorJson(const ParameterVector& v) {
  return std::vector<double>(v.data(), v.data() + v.size());
}

ParameterVector ParameterVectorFromJson(const nlohmann::json& json) {
  const std::vector<double> values = TrialDoubles(json);
  if (values.size() != 7) {
    throw std::invalid_argument(
        fmt::format("trial result: a parameter vector has 7 entries, got {}", values.size()));
  }
  return Eigen::Map<const ParameterVector>(values.data());
}

nlohmann::json ParametersTrialJson(const Parameters& p) {
  nlohmann::json json = nlohmann::json::object();
  for (std::string_view name : kAllParameterNames) {
    if (const std::optional<double> value = FindParameter(p, name)) json[std::string(name)] = *value;
  }
  json["friction_velocity"] = p.friction_velocity;
  return json;
}

Parameters ParametersFromTrialJson(const nlohmann::json& json) {
  Parameters p;
  for (const auto& [name, value] : json.items()) {
    if (name == "friction_velocity") {
      p.friction_velocity = TrialDouble(value);
    } else {
      SetParameter(&p, name, TrialDouble(value));
    }
  }
  return p;
}

std::filesystem::path TrialFilePath(const CommonOptions& common, std::string_view stage,
                                    std::string_view hash, std::size_t index) {
  return common.out / "trials" / fmt::format("{}.{}.{}.json", stage, hash, index);
}

std::string StageHash(const CommonOptions& common, std::string_view stage, std::size_t count) {
  const std::string key = fmt::format("{}\n{}\n{}\n{}\n{}", common.name, common.configuration,
                                      common.git_revision, stage, count);
  return fmt::format("{:016x}", Fnv1a(key));
}

std::vector<std::string> RunSerializedTrials(const CommonOptions& common, std::string_view stage,
                                             std::string_view label, std::size_t count,
                                             const std::function<std::string(std::size_t)>& body) {
  for (const char c : stage) {
    HOSMID_CHECK(std::isalnum(static_cast<unsigned char>(c)) || c == '-' || c == '_');
  }
  Cluster& cluster = Cluster::Get();
  const bool root = cluster.is_root();
  const std::string hash = StageHash(common, stage, count);
  std::vector<std::string> texts(count);

  // Which trials are done already (rank 0 reads the files), known to every rank.
  std::string have(count, '0');
  if (root && common.resume) {
    for (std::size_t i = 0; i < count; ++i) {
      texts[i] = ReadTrialFile(TrialFilePath(common, stage, hash, i), stage, hash, i);
      if (!texts[i].empty()) have[i] = '1';
    }
  }
  cluster.Broadcast(&have);
  std::vector<std::size_t> missing;
  for (std::size_t i = 0; i < count; ++i) {
    if (have[i] == '0') missing.push_back(i);
  }
  const std::size_t resumed = count - missing.size();
  common.trials_resumed += resumed;
  common.trials_computed += missing.size();
  if (common.resume) {
    Note(fmt::format("{}: {}: {} of {} trials resumed from {}", common.name, label, resumed, count,
                     (common.out / "trials").string()));
  }

  // This rank's share: every size-th missing trial from the rank-th.
  std::vector<std::size_t> share;
  for (std::size_t j = static_cast<std::size_t>(cluster.rank()); j < missing.size();
       j += static_cast<std::size_t>(cluster.size())) {
    share.push_back(missing[j]);
  }

  Mailbox mailbox;
  std::jthread workers([&] {
    try {
      ParallelFor(share.size(), common.threads, [&](std::size_t k) {
        std::string text = body(share[k]);
        std::lock_guard lock(mailbox.mutex);
        mailbox.finished.emplace_back(share[k], std::move(text));
        mailbox.ready.notify_one();
      });
    } catch (...) {
      std::lock_guard lock(mailbox.mutex);
      mailbox.error = std::current_exception();
    }
    std::lock_guard lock(mailbox.mutex);
    mailbox.workers_done = true;
    mailbox.ready.notify_one();
  });

  // The main thread: rank 0 stores and writes every trial (its own and the others'),
  // the other ranks send theirs to rank 0.
  static const std::size_t kill_after = KillAfterTrials();
  static std::size_t written = 0;  // trial files written by this process, every stage
  std::size_t outstanding = missing.size();  // rank 0: trials not yet received
  Progress progress(common.name, std::string(label), count, ProgressEnabled(common), resumed);
  auto accept = [&](std::size_t index, std::string text) {
    HOSMID_CHECK(index < count && have[index] == '0');
    nlohmann::json file{{"experiment", common.name}, {"stage", stage}, {"trial", index}, {"hash", hash}};
    file["result"] = nlohmann::json::parse(text);
    WriteFileAtomically(TrialFilePath(common, stage, hash, index), file.dump() + "\n");
    texts[index] = std::move(text);
    have[index] = '1';
    --outstanding;
    progress.Advance();
    if (kill_after > 0 && ++written >= kill_after) std::raise(SIGKILL);
  };
  if (root && !missing.empty()) std::filesystem::create_directories(common.out / "trials");
  // Rank 0 of several polls for the others' messages; otherwise the workers wake us.
  const auto period = cluster.size() > 1 ? std::chrono::milliseconds(2) : std::chrono::milliseconds(500);
  bool workers_done = false;
  std::exception_ptr error;
  while (true) {
    std::vector<std::pair<std::size_t, std::string>> finished;
    {
      std::unique_lock lock(mailbox.mutex);
      mailbox.ready.wait_for(lock, period, [&] {
        return !mailbox.finished.empty() || (mailbox.workers_done && !workers_done);
      });
      finished.swap(mailbox.finished);
      workers_done = mailbox.workers_done;
      error = mailbox.error;
    }
    for (auto& [index, text] : finished) {
      if (root) {
        accept(index, std::move(text));
      } else {
        cluster.Send(0, kTrialTag, fmt::format("{}\n", index) + text);
      }
    }
    if (error) break;
    if (root) {
      int from = 0, tag = 0;
      std::string message;
      while (cluster.TryReceive(&from, &tag, &message)) {
        HOSMID_CHECK(tag == kTrialTag);
        const std::size_t newline = message.find('\n');
        HOSMID_CHECK(newline != std::string::npos);
        accept(std::stoull(message.substr(0, newline)), message.substr(newline + 1));
      }
      if (workers_done && outstanding == 0) break;
    } else if (workers_done) {
      break;
    }
  }
  workers.join();
  progress.Finish();
  if (error) std::rethrow_exception(error);

  // Every trial on every rank: "<length>\n<text>" each.
  if (cluster.size() > 1) {
    std::string all;
    if (root) {
      for (const std::string& text : texts) all += fmt::format("{}\n", text.size()) + text;
    }
    cluster.Broadcast(&all);
    if (!root) {
      std::size_t at = 0;
      for (std::size_t i = 0; i < count; ++i) {
        const std::size_t newline = all.find('\n', at);
        HOSMID_CHECK(newline != std::string::npos);
        const std::size_t length = std::stoull(all.substr(at, newline - at));
        texts[i] = all.substr(newline + 1, length);
        at = newline + 1 + length;
      }
      HOSMID_CHECK(at == all.size());
    }
  }
  return texts;
}

}  // namespace hosmid::experiments
