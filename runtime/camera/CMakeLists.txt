# The frame's camera (thesis §5.5.1-5.5.2): images, marker detection, reconstruction, the
# curvature sensor, a synthetic renderer and calibration. Runs on the rig PC: Eigen (header
# only) and, when present, libpng; no models, no Ipopt/Ceres/NLopt. from_rig.hpp (header only)
# converts a models::Rig for code that links the models anyway.
add_library(smactl_runtime_camera
  src/geometry.cpp
  src/image.cpp
  src/detect.cpp
  src/render.cpp
  src/source.cpp
  src/v4l2.cpp
  src/sensor.cpp
  src/calibrate.cpp
  src/camera_daq.cpp
)
add_library(smactl::runtime_camera ALIAS smactl_runtime_camera)
target_include_directories(smactl_runtime_camera PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# camera_daq.cpp: the camera as the runtime's curvature sensor (a DAQ decorator, smactl run --camera)
target_link_libraries(smactl_runtime_camera PUBLIC Eigen3::Eigen smactl_runtime_core)
find_package(PNG QUIET)
if(PNG_FOUND)
  target_link_libraries(smactl_runtime_camera PRIVATE PNG::PNG)
  target_compile_definitions(smactl_runtime_camera PRIVATE SMACTL_CAMERA_HAVE_PNG)
else()
  message(STATUS "smactl camera: libpng not found, frames are PGM only")
endif()
