# The lightweight executor: links nothing heavy (no Ipopt, Ceres or NLopt). Only the public
# header exists so far; later issues add the loop, PI, safety and DAQ backends.
add_library(smactl_runtime INTERFACE)
add_library(smactl::runtime ALIAS smactl_runtime)
target_include_directories(smactl_runtime INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
