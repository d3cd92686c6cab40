include(GoogleTest)
add_executable(smactl_tests
  test_constitutive.cpp
  test_material.cpp
  test_csv.cpp
  test_beam_thermal.cpp
  test_plants.cpp
  test_rig.cpp
  test_inverse_model.cpp
  test_ipopt_schedule.cpp
  test_trajectory.cpp
  test_linear_models.cpp
  test_pi_tuning.cpp
  test_identify_tensile.cpp
  test_identify_thermal.cpp
)
# Ceres only for ceres::Jet (derivatives through the templated model).
target_link_libraries(smactl_tests PRIVATE smactl::models smactl::trajectories smactl::optimizer
  smactl::runtime smactl::runtime_sim Ceres::ceres GTest::gtest_main)
target_link_libraries(smactl_tests PRIVATE smactl::identify)
target_compile_definitions(smactl_tests PRIVATE SMACTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(smactl_tests DISCOVERY_TIMEOUT 60)

# End-to-end tests of the command line: run the built smactl binary.
add_executable(smactl_cli_tests test_cli.cpp test_cli_schedule.cpp test_cli_simulate.cpp test_cli_trajectory.cpp test_cli_tune.cpp test_cli_tune_simulate.cpp
  test_cli_identify.cpp test_cli_identify_thermal.cpp)
target_link_libraries(smactl_cli_tests PRIVATE smactl::trajectories nlohmann_json::nlohmann_json
  GTest::gtest_main)
target_compile_definitions(smactl_cli_tests PRIVATE SMACTL_BIN="$<TARGET_FILE:smactl>"
  SMACTL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(smactl_cli_tests smactl)
gtest_discover_tests(smactl_cli_tests DISCOVERY_TIMEOUT 60)
