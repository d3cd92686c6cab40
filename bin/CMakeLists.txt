add_executable(smactl main.cpp cmd_tune.cpp cmd_model.cpp cmd_material.cpp cmd_simulate.cpp cmd_schedule.cpp cmd_trajectory.cpp cmd_identify.cpp)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_identify_thermal.cpp)
  target_sources(smactl PRIVATE cmd_identify_thermal.cpp)
  target_compile_definitions(smactl PRIVATE SMACTL_HAVE_IDENTIFY_THERMAL)
endif()
target_link_libraries(smactl PRIVATE smactl::models smactl::trajectories smactl::optimizer
  smactl::identify smactl::runtime smactl::runtime_sim CLI11::CLI11 nlohmann_json::nlohmann_json)
