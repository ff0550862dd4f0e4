// libFuzzer target: the recording CSV reader (core/recording.h) on arbitrary bytes, as a
// recording and as a torque file. Bad input must end in std::invalid_argument (one
// message); anything else — another exception, a crash, a sanitizer report — is a bug.
// A recording that is accepted must satisfy the docs/conventions.md §5 invariants.

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <string>

#include "core/check.h"
#include "core/recording.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (const bool torques_only : {false, true}) {
    std::istringstream in(text);
    try {
      const hosmid::Recording r = torques_only ? hosmid::ParseTorqueCsv(in, "fuzz.csv")
                                               : hosmid::ParseRecordingCsv(in, "fuzz.csv");
      HOSMID_CHECK(r.size() >= 2 && r.size() <= hosmid::kMaxRecordingRows);
      r.Validate();  // what the reader accepts, Validate accepts
    } catch (const std::invalid_argument&) {
      // Bad input, reported.
    }
  }
  return 0;
}
