add_executable(smactl main.cpp cmd_model.cpp cmd_material.cpp)
target_link_libraries(smactl PRIVATE smactl::models smactl::trajectories smactl::optimizer
  smactl::identify smactl::runtime CLI11::CLI11 nlohmann_json::nlohmann_json)
