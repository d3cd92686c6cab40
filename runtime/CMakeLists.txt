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

# Runtime core (docs/runtime.md): DAQ lifecycle, loop, safety, log ring, sim-remote
# client, fault injection. Depends on nothing but the C++ library, pthreads and the header-only
# smactl::common.
find_package(Threads REQUIRED)
add_library(smactl_runtime_core src/config.cpp src/schedule.cpp src/clock.cpp src/daq.cpp src/loop.cpp
  src/log_sink.cpp src/remote.cpp src/fault_daq.cpp)
add_library(smactl::runtime_core ALIAS smactl_runtime_core)
target_include_directories(smactl_runtime_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(smactl_runtime_core PUBLIC Threads::Threads smactl::common)
target_link_libraries(smactl_runtime INTERFACE smactl_runtime_core)
# The simulated rig behind the DAQ interface, in-process (sim) and served to sim-remote.
target_sources(smactl_runtime_sim PRIVATE sim/src/sim_daq.cpp sim/src/rig_config.cpp sim/src/rig_server.cpp)
# Real hardware through comedilib: a separate target, so that only what needs it links it.
add_library(smactl_runtime_comedi comedi/src/comedi_daq.cpp)
add_library(smactl::runtime_comedi ALIAS smactl_runtime_comedi)
target_include_directories(smactl_runtime_comedi PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/comedi/include)
target_link_libraries(smactl_runtime_comedi PUBLIC smactl_runtime_core PRIVATE PkgConfig::COMEDI)

# The frame camera sensor (runtime/camera, docs/camera.md).
add_subdirectory(camera)
