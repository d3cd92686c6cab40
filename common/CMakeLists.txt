# Header-only strict input helpers (number parsing, bounded file reading, message escaping),
# shared by the models, the trajectories and the runtime core (which links nothing else).
add_library(smactl_common INTERFACE)
add_library(smactl::common ALIAS smactl_common)
target_include_directories(smactl_common INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
