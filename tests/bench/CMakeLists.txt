# Benchmarks (Google Benchmark). Each measures a target against its baseline in the same run.
# Run them with tests/bench/run (not part of ctest).

# relation_bench: assembly-relation classification vs. brute-force Gaussian-sphere sampling.
add_executable(relation_bench relation_bench.cpp)
target_link_libraries(relation_bench PRIVATE apo::relation_classifier_core benchmark::benchmark
  apo_warnings)
