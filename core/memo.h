#ifndef HOSMID_CORE_MEMO_H_
#define HOSMID_CORE_MEMO_H_

// Remembered answers of pure, costly functions that the pipeline asks more than once with
// the same inputs (docs/architecture.md, "Threads and remembered answers"): the key is a
// vector of doubles compared bit for bit — every input's numbers, and for long arrays
// (records) their length and a 64-bit hash of their bytes (HashBytes).

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <deque>
#include <mutex>
#include <optional>
#include <utility>
#include <vector>

namespace hosmid {

/// A 64-bit hash of `bytes` bytes at `data`, continuing `seed` (8 bytes at a time, a
/// multiply–xorshift mix per word; not cryptographic).
inline std::uint64_t HashBytes(const void* data, std::size_t bytes, std::uint64_t seed = 0x9E3779B97F4A7C15ULL) {
  const auto* p = static_cast<const unsigned char*>(data);
  std::uint64_t h = seed ^ (bytes * 0xFF51AFD7ED558CCDULL);
  auto mix = [&h](std::uint64_t w) {
    w *= 0xC4CEB9FE1A85EC53ULL;
    w ^= w >> 33;
    h = (h ^ w) * 0x9E3779B97F4A7C15ULL;
    h ^= h >> 29;
  };
  std::size_t i = 0;
  for (; bytes >= 8 && i <= bytes - 8; i += 8) {
    std::uint64_t w = 0;
    std::memcpy(&w, p + i, 8);
    mix(w);
  }
  std::uint64_t tail = 0;
  if (bytes > i) std::memcpy(&tail, p + i, bytes - i);  // (an empty array's data() may be null)
  mix(tail ^ 0x8000000000000000ULL);
  return h;
}

/// The hash as a key entry (its bits in a double).
inline double HashKey(std::uint64_t hash) {
  double d = 0.0;
  std::memcpy(&d, &hash, sizeof d);
  return d;
}

/// The last `capacity` (key, value) pairs remembered; thread-safe.
template <typename Value>
class RecentResults {
 public:
  explicit RecentResults(std::size_t capacity) : capacity_(capacity) {}

  std::optional<Value> Find(const std::vector<double>& key) const {
    const std::lock_guard<std::mutex> lock(mutex_);
    for (const auto& [k, v] : entries_) {
      if (k.size() == key.size() && std::memcmp(k.data(), key.data(), key.size() * sizeof(double)) == 0) return v;
    }
    return std::nullopt;
  }

  void Remember(std::vector<double> key, Value value) {
    const std::lock_guard<std::mutex> lock(mutex_);
    entries_.emplace_front(std::move(key), std::move(value));
    if (entries_.size() > capacity_) entries_.pop_back();
  }

 private:
  std::size_t capacity_;
  mutable std::mutex mutex_;
  std::deque<std::pair<std::vector<double>, Value>> entries_;
};

}  // namespace hosmid

#endif  // HOSMID_CORE_MEMO_H_
