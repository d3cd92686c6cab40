add_executable(smactl main.cpp cmd_tune.cpp cmd_model.cpp cmd_material.cpp cmd_simulate.cpp cmd_schedule.cpp cmd_trajectory.cpp)
target_link_libraries(smactl PRIVATE smactl::models smactl::trajectories smactl::optimizer
  smactl::identify smactl::runtime smactl::runtime_sim CLI11::CLI11 nlohmann_json::nlohmann_json)
