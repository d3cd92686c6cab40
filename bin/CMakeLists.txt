add_executable(smactl main.cpp cmd_tune.cpp cmd_model.cpp cmd_material.cpp cmd_rig.cpp cmd_simulate.cpp cmd_schedule.cpp cmd_trajectory.cpp cmd_identify.cpp
  cmd_report.cpp cmd_demo.cpp)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmd_identify_thermal.cpp)
  target_sources(smactl PRIVATE cmd_identify_thermal.cpp)
  target_compile_definitions(smactl PRIVATE SMACTL_HAVE_IDENTIFY_THERMAL)
endif()
target_link_libraries(smactl PRIVATE smactl::models smactl::trajectories smactl::optimizer
  smactl::identify smactl::runtime smactl::runtime_sim CLI11::CLI11 nlohmann_json::nlohmann_json)
# `smactl demo` reads the sample logs of the source tree unless --examples says otherwise.
target_compile_definitions(smactl PRIVATE SMACTL_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")

# The runtime (docs/runtime.md): `run` and `rig-sim` in smactl, and alone in smactl-run, which links only
# the runtime targets + models/trajectories (rig and schedule files, the simulated rig) + CLI11:
# no Ipopt, Ceres or NLopt (tests/test_cli_run.cpp checks it).
target_sources(smactl PRIVATE cmd_run.cpp cmd_rig_sim.cpp)
target_link_libraries(smactl PRIVATE smactl::runtime_comedi)
add_executable(smactl-run smactl_run.cpp cmd_run.cpp cmd_rig_sim.cpp)
target_link_libraries(smactl-run PRIVATE smactl::runtime_core smactl::runtime_sim smactl::runtime_comedi
  CLI11::CLI11 nlohmann_json::nlohmann_json)

# `smactl camera` (docs/camera.md): the frame's camera shape measurement.
target_sources(smactl PRIVATE cmd_camera.cpp)
target_link_libraries(smactl PRIVATE smactl::runtime_camera)
# `run --camera` (docs/camera.md): the camera as the frame rig's sensor, in smactl-run too.
target_link_libraries(smactl-run PRIVATE smactl::runtime_camera)
