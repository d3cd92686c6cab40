# The default material is compiled in from its file so that there is one source of truth.
set(SMACTL_DEFAULT_MATERIAL_FILE ${PROJECT_SOURCE_DIR}/examples/materials/niti-default.yaml)
file(READ ${SMACTL_DEFAULT_MATERIAL_FILE} SMACTL_DEFAULT_MATERIAL_YAML)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${SMACTL_DEFAULT_MATERIAL_FILE})
configure_file(src/default_material_yaml.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/default_material_yaml.hpp @ONLY)

# The thesis rigs (examples/rigs/) are compiled in as well: `--rig mass` works anywhere.
set(SMACTL_BUILTIN_RIG_NAMES mass bias-spring differential finger beam frame)
set(SMACTL_BUILTIN_RIGS_ENTRIES "")
foreach(rig ${SMACTL_BUILTIN_RIG_NAMES})
  set(rig_file ${PROJECT_SOURCE_DIR}/examples/rigs/${rig}.yaml)
  file(READ ${rig_file} rig_text)
  string(APPEND SMACTL_BUILTIN_RIGS_ENTRIES "  {\"${rig}\", R\"smactl_yaml(${rig_text})smactl_yaml\"},\n")
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${rig_file})
endforeach()
configure_file(src/builtin_rigs_yaml.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/builtin_rigs_yaml.hpp @ONLY)

add_library(smactl_models
  src/material.cpp
  src/wire.cpp
  src/thesis_wire.cpp
  src/history.cpp
  src/rig.cpp
  src/plant.cpp
  src/virtual_rig.cpp
  src/simulate.cpp
  src/finger.cpp
  src/beam_thermal.cpp
  src/reachability.cpp
)
add_library(smactl::models ALIAS smactl_models)
target_include_directories(smactl_models
  PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
  PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(smactl_models PUBLIC Eigen3::Eigen smactl::common PRIVATE yaml-cpp)
