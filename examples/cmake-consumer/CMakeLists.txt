# A separate project using an installed hosmid: cmake -S . -B build -DCMAKE_PREFIX_PATH=P
# (P the prefix of `cmake --install`), then build/identify_csv RECORD.csv [ESTIMATOR].
cmake_minimum_required(VERSION 3.25)
project(hosmid_consumer LANGUAGES CXX)

find_package(hosmid 0.1 REQUIRED)

add_executable(identify_csv main.cc)
target_link_libraries(identify_csv PRIVATE hosmid::estimators)
target_compile_features(identify_csv PRIVATE cxx_std_20)
