add_library(smactl_optimizer src/material_design.cpp src/linear_models.cpp src/inverse_model.cpp
  src/pi_tuning.cpp src/ipopt_schedule.cpp)
add_library(smactl::optimizer ALIAS smactl_optimizer)
target_include_directories(smactl_optimizer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# runtime_sim (runtime/CMakeLists.txt, processed later) for tuning on the simulated rig:
# pi_tuning.hpp uses its ControllerMode, hence PUBLIC.
target_link_libraries(smactl_optimizer PUBLIC smactl::trajectories smactl::runtime_sim
  PRIVATE NLopt::nlopt PkgConfig::IPOPT)
