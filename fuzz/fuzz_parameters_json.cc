// libFuzzer target: the parameters JSON reader (core/parameters.h ParametersFromJson,
// what `simulate --params FILE.json` reads) on arbitrary bytes. Bad input must end in
// std::invalid_argument; accepted parameters must be valid and survive the round trip
// through ParametersToJson unchanged.

#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <string_view>

#include "core/check.h"
#include "core/parameters.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  hosmid::Parameters p;
  try {
    p = hosmid::ParametersFromJson(text);
  } catch (const std::invalid_argument&) {
    return 0;  // bad input, reported
  }
  std::string why;
  HOSMID_CHECK(p.IsValid(&why));
  const std::string json = hosmid::ParametersToJson(p);
  HOSMID_CHECK(hosmid::ParametersToJson(hosmid::ParametersFromJson(json)) == json);
  return 0;
}
