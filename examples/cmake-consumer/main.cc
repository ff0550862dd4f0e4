// identify_csv RECORD.csv [ESTIMATOR]: the gyroscope's parameters from a recording CSV,
// through the installed hosmid package (what `hosmid identify` prints).

#include <exception>
#include <iostream>
#include <string>
#include <vector>

#include <hosmid/core/recording.h>
#include <hosmid/estimators/identify.h>

int main(int argc, char** argv) {
  if (argc < 2) {
    std::cerr << "usage: identify_csv RECORD.csv [ESTIMATOR]\n";
    return 2;
  }
  try {
    const std::vector<hosmid::Recording> records = {hosmid::ReadRecordingCsv(argv[1])};
    const std::vector<std::string> names = {argv[1]};
    hosmid::IdentifyRequest request;
    if (argc > 2) request.estimator = argv[2];
    const hosmid::Identification result = hosmid::Identify(records, names, request);
    if (!result.usable()) throw std::runtime_error(result.FailureMessage());
    std::cout << result.Report();
  } catch (const std::exception& e) {
    std::cerr << "identify_csv: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
