# Google Benchmark programs (scripts/bench.sh builds them in Release and runs them;
# numbers in docs/performance.md). Speed is measured here, never asserted in a unit test.
add_executable(smactl_bench_drivers bench_drivers.cpp)
target_link_libraries(smactl_bench_drivers PRIVATE smactl::models benchmark::benchmark_main)
add_executable(smactl_bench_plants bench_plants.cpp)
target_link_libraries(smactl_bench_plants PRIVATE smactl::models benchmark::benchmark_main)
