# Google Benchmark programs (scripts/bench.sh builds them in Release and runs them;
# numbers in docs/results/performance.md). Speed is measured here, never asserted in a unit test.
add_executable(smactl_bench_drivers bench_drivers.cpp)
target_link_libraries(smactl_bench_drivers PRIVATE smactl::models benchmark::benchmark_main)
add_executable(smactl_bench_plants bench_plants.cpp)
target_link_libraries(smactl_bench_plants PRIVATE smactl::models benchmark::benchmark_main)
add_executable(smactl_bench_identify bench_identify.cpp)
target_link_libraries(smactl_bench_identify PRIVATE smactl::identify benchmark::benchmark_main)
target_compile_definitions(smactl_bench_identify PRIVATE SMACTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(smactl_bench_identify_thermal bench_identify_thermal.cpp)
target_link_libraries(smactl_bench_identify_thermal PRIVATE smactl::identify smactl::models
  benchmark::benchmark_main)
target_compile_definitions(smactl_bench_identify_thermal PRIVATE
  SMACTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(smactl_bench_ipopt bench_ipopt.cpp)
target_link_libraries(smactl_bench_ipopt PRIVATE smactl::optimizer smactl::models benchmark::benchmark_main)
# The frame's camera: detection and reconstruction per frame (docs/camera.md).
add_executable(smactl_bench_camera bench_camera.cpp)
target_link_libraries(smactl_bench_camera PRIVATE smactl::runtime_camera benchmark::benchmark_main)
add_executable(smactl_bench_runtime bench_runtime.cpp)
target_link_libraries(smactl_bench_runtime PRIVATE smactl::runtime_core smactl::runtime_sim benchmark::benchmark_main)
