# Ceres identification problems (docs/identification.md): tolerant log readers shared by the fits (logs.cpp),
# material from tensile logs (tensile.cpp), lumped and beam thermal fits (thermal.cpp).
add_library(smactl_identify src/logs.cpp src/tensile.cpp)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/thermal.cpp)
  target_sources(smactl_identify PRIVATE src/thermal.cpp)
endif()
add_library(smactl::identify ALIAS smactl_identify)
target_include_directories(smactl_identify PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(smactl_identify PUBLIC smactl::trajectories smactl::models Ceres::ceres)
