# The lightweight executor: links nothing heavy (no Ipopt, Ceres or NLopt, not even the models).
# The PI law lives here so that exactly this code runs on the rig.
add_library(smactl_runtime INTERFACE)
add_library(smactl::runtime ALIAS smactl_runtime)
target_include_directories(smactl_runtime INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)

# The one place the runtime touches the models: closed-loop runs against the simulated rig.
add_library(smactl_runtime_sim sim/src/closed_loop.cpp)
add_library(smactl::runtime_sim ALIAS smactl_runtime_sim)
target_include_directories(smactl_runtime_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/sim/include)
target_link_libraries(smactl_runtime_sim PUBLIC smactl::runtime smactl::models smactl::trajectories)
