add_library(smactl_trajectories src/csv.cpp src/schedule.cpp src/trajectory.cpp src/plot.cpp
  src/report.cpp src/tracking.cpp)
add_library(smactl::trajectories ALIAS smactl_trajectories)
target_include_directories(smactl_trajectories PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(smactl_trajectories PUBLIC smactl::models)
