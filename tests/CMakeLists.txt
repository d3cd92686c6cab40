include(GoogleTest)
add_executable(smactl_tests
  test_constitutive.cpp
)
target_link_libraries(smactl_tests PRIVATE smactl::models smactl::trajectories GTest::gtest_main)
gtest_discover_tests(smactl_tests DISCOVERY_TIMEOUT 60)
