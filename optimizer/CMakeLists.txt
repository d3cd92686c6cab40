add_library(smactl_optimizer src/material_design.cpp src/linear_models.cpp src/inverse_model.cpp)
add_library(smactl::optimizer ALIAS smactl_optimizer)
target_include_directories(smactl_optimizer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(smactl_optimizer PUBLIC smactl::trajectories PRIVATE NLopt::nlopt)
