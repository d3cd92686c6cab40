include(GoogleTest)
add_executable(smactl_tests
  test_constitutive.cpp
  test_temperature_driver.cpp
  test_material.cpp
  test_csv.cpp
  test_beam_thermal.cpp
  test_plants.cpp
  test_rig.cpp
  test_reachability.cpp
  test_inverse_model.cpp
  test_ipopt_schedule.cpp
  test_kkt_ldl.cpp
  test_trajectory.cpp
  test_linear_models.cpp
  test_pi_tuning.cpp
  test_identify_tensile.cpp
  test_identify_thermal.cpp
)
# Ceres only for ceres::Jet (derivatives through the templated model).
target_link_libraries(smactl_tests PRIVATE smactl::models smactl::trajectories smactl::optimizer
  smactl::runtime smactl::runtime_sim Ceres::ceres GTest::gtest_main)
target_link_libraries(smactl_tests PRIVATE smactl::identify smactl::kkt_ldl)
target_compile_definitions(smactl_tests PRIVATE SMACTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(smactl_tests DISCOVERY_TIMEOUT 60)

# End-to-end tests of the command line: run the built smactl binary.
add_executable(smactl_cli_tests test_cli.cpp test_cli_schedule.cpp test_cli_simulate.cpp test_cli_trajectory.cpp test_cli_tune.cpp test_cli_tune_simulate.cpp
  test_cli_identify.cpp test_cli_identify_thermal.cpp test_cli_demo.cpp)
target_link_libraries(smactl_cli_tests PRIVATE smactl::trajectories nlohmann_json::nlohmann_json
  GTest::gtest_main)
target_compile_definitions(smactl_cli_tests PRIVATE SMACTL_BIN="$<TARGET_FILE:smactl>"
  SMACTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(smactl_cli_tests smactl)
gtest_discover_tests(smactl_cli_tests DISCOVERY_TIMEOUT 60)

# The runtime (docs/runtime.md): its own executables, so that they do not relink smactl_tests.
add_executable(smactl_runtime_tests test_runtime.cpp test_runtime_sim.cpp test_runtime_limits.cpp
  test_runtime_faults.cpp)
target_link_libraries(smactl_runtime_tests PRIVATE smactl::runtime_core smactl::runtime_sim GTest::gtest_main)
target_compile_definitions(smactl_runtime_tests PRIVATE SMACTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(smactl_runtime_tests DISCOVERY_TIMEOUT 60)
# Counting operator new/delete: no allocation in the loop (its own executable).
add_executable(smactl_runtime_alloc_tests test_runtime_alloc.cpp)
target_link_libraries(smactl_runtime_alloc_tests PRIVATE smactl::runtime_core smactl::runtime_sim GTest::gtest_main)
# the replacement operator new/delete are malloc/free underneath: GCC sees new paired with free
target_compile_options(smactl_runtime_alloc_tests PRIVATE -Wno-mismatched-new-delete)
target_compile_definitions(smactl_runtime_alloc_tests PRIVATE SMACTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(smactl_runtime_alloc_tests DISCOVERY_TIMEOUT 60)
# `smactl run` / `rig-sim` / `smactl-run` end to end.
add_executable(smactl_runtime_cli_tests test_cli_run.cpp)
target_link_libraries(smactl_runtime_cli_tests PRIVATE smactl::trajectories nlohmann_json::nlohmann_json GTest::gtest_main)
target_compile_definitions(smactl_runtime_cli_tests PRIVATE SMACTL_BIN="$<TARGET_FILE:smactl>"
  SMACTL_RUN_BIN="$<TARGET_FILE:smactl-run>" SMACTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(smactl_runtime_cli_tests smactl smactl-run)
gtest_discover_tests(smactl_runtime_cli_tests DISCOVERY_TIMEOUT 60)

# The frame's camera (docs/camera.md): unit tests in their own executable, CLI tests too.
add_executable(smactl_camera_tests test_camera.cpp test_camera_accuracy.cpp)
target_link_libraries(smactl_camera_tests PRIVATE smactl::runtime_camera smactl::models
  smactl::runtime GTest::gtest_main)
target_compile_definitions(smactl_camera_tests PRIVATE SMACTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(smactl_camera_tests DISCOVERY_TIMEOUT 60)
# Counting operator new/delete: CameraDaq::read in the runtime's loop does not allocate (its own executable).
add_executable(smactl_camera_alloc_tests test_camera_alloc.cpp)
target_link_libraries(smactl_camera_alloc_tests PRIVATE smactl::runtime_camera smactl::models
  smactl::runtime_core smactl::runtime_sim GTest::gtest_main)
# the replacement operator new/delete are malloc/free underneath: GCC sees new paired with free
target_compile_options(smactl_camera_alloc_tests PRIVATE -Wno-mismatched-new-delete)
gtest_discover_tests(smactl_camera_alloc_tests DISCOVERY_TIMEOUT 60)
add_executable(smactl_cli_camera_tests test_cli_camera.cpp)
target_link_libraries(smactl_cli_camera_tests PRIVATE smactl::trajectories nlohmann_json::nlohmann_json
  GTest::gtest_main)
target_compile_definitions(smactl_cli_camera_tests PRIVATE SMACTL_BIN="$<TARGET_FILE:smactl>"
  SMACTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(smactl_cli_camera_tests smactl)
gtest_discover_tests(smactl_cli_camera_tests DISCOVERY_TIMEOUT 60)

# Hostile input: the strict parsers, duplicate YAML keys, bounded files, the sim-remote client and
# rig-sim against malformed datagrams and a second client, the comedi conversion checks; and the
# seeded fuzz runs of every parser (test_fuzz.cpp, a few seconds each). Loopback UDP only.
add_executable(smactl_input_tests test_input.cpp test_fuzz.cpp)
target_link_libraries(smactl_input_tests PRIVATE smactl::runtime_core smactl::runtime_sim smactl::runtime_comedi
  GTest::gtest_main)
target_compile_definitions(smactl_input_tests PRIVATE SMACTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(smactl_input_tests DISCOVERY_TIMEOUT 60)
add_executable(smactl_input_cli_tests test_cli_input.cpp)
target_compile_definitions(smactl_input_cli_tests PRIVATE SMACTL_BIN="$<TARGET_FILE:smactl>"
  SMACTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
target_link_libraries(smactl_input_cli_tests PRIVATE GTest::gtest_main)
add_dependencies(smactl_input_cli_tests smactl)
gtest_discover_tests(smactl_input_cli_tests DISCOVERY_TIMEOUT 60)
