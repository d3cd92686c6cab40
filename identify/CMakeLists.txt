# Ceres identification problems (issue: identify parameters from logs). Only the public header
# exists so far; the target is here so that the layout and dependency direction are fixed.
add_library(smactl_identify INTERFACE)
add_library(smactl::identify ALIAS smactl_identify)
target_include_directories(smactl_identify INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(smactl_identify INTERFACE smactl::trajectories Ceres::ceres)
