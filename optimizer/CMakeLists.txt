find_package(Threads REQUIRED)  # ipopt_schedule.cpp: the closed-loop runs on two threads
add_library(smactl_optimizer src/material_design.cpp src/linear_models.cpp src/inverse_model.cpp
  src/pi_tuning.cpp src/ipopt_schedule.cpp)
add_library(smactl::optimizer ALIAS smactl_optimizer)
target_include_directories(smactl_optimizer PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# runtime_sim (runtime/CMakeLists.txt, processed later) for tuning on the simulated rig:
# pi_tuning.hpp uses its ControllerMode, hence PUBLIC.
target_link_libraries(smactl_optimizer PUBLIC smactl::trajectories smactl::runtime_sim
  PRIVATE NLopt::nlopt PkgConfig::IPOPT Threads::Threads)

# The LDL^T solver Ipopt loads through its Pardiso interface (kkt_ldl.cpp): a shared library
# named libpardiso.so, because Ipopt 3.11's loader dlopen()s that name at every solve, which finds
# this library, already loaded by the optimizer, by its soname. No VERSION/SOVERSION: the soname
# must stay libpardiso.so.
add_library(smactl_kkt_ldl SHARED src/kkt_ldl.cpp)
add_library(smactl::kkt_ldl ALIAS smactl_kkt_ldl)
set_target_properties(smactl_kkt_ldl PROPERTIES OUTPUT_NAME pardiso)
target_include_directories(smactl_kkt_ldl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
if(NOT SMACTL_SANITIZE)  # clang leaves the sanitizers' runtime out of shared libraries
  target_link_options(smactl_kkt_ldl PRIVATE -Wl,--no-undefined)
endif()
find_path(SUITESPARSE_LDL_INCLUDE_DIR ldl.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(SUITESPARSE_LDL_LIBRARY ldl REQUIRED)
find_library(SUITESPARSE_AMD_LIBRARY amd REQUIRED)
target_include_directories(smactl_kkt_ldl PRIVATE ${SUITESPARSE_LDL_INCLUDE_DIR})
target_link_libraries(smactl_kkt_ldl PRIVATE ${SUITESPARSE_LDL_LIBRARY} ${SUITESPARSE_AMD_LIBRARY})
target_link_libraries(smactl_optimizer PRIVATE smactl_kkt_ldl ${CMAKE_DL_LIBS})
