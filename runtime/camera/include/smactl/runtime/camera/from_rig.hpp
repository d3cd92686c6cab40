// The camera of a frame rig file (its `camera:` section, models::CameraParameters) as the
// camera library's geometry and detector settings. Header-only so that smactl_runtime_camera
// itself does not link the models; include it where the rig file is at hand (bin, tests, run).
#pragma once

#include <smactl/models/rig.hpp>
#include <smactl/runtime/camera/detect.hpp>
#include <smactl/runtime/camera/geometry.hpp>

namespace smactl::runtime::camera {

/// Throws CameraError naming the rig when it is not a frame or has no camera section.
inline CameraGeometry camera_geometry(const models::Rig& rig) {
  if (rig.type != models::RigType::frame || !rig.camera || !rig.beam) {
    throw CameraError(rig.source + ": rig '" + rig.name + "' (type " + models::to_string(rig.type) +
                      ") has no camera: expected a frame rig with a 'camera:' section "
                      "(examples/rigs/frame.yaml)");
  }
  const models::CameraParameters& c = *rig.camera;
  CameraGeometry g;
  g.distance_S_m = c.distance_S_m;
  g.lens_to_ccd_B_m = c.lens_to_ccd_B_m;
  g.pixel_size_m = c.pixel_size_m;
  g.width_px = c.image_width_px;
  g.height_px = c.image_height_px;
  g.principal_x_px = c.principal_point_px[0];
  g.principal_y_px = c.principal_point_px[1];
  g.frame_angle_rad = c.frame_angle_rad;
  g.marker_diameter_m = c.marker_diameter_m;
  g.side_m = rig.beam->length_m;
  g.frame_offset_m = c.frame_offset_m;
  g.frame_height_m = c.frame_height_m;
  try {
    g.validate();
  } catch (const CameraError& e) {
    throw CameraError(rig.source + ": section 'camera': " + e.what());
  }
  return g;
}

inline DetectorConfig detector_config(const models::Rig& rig) {
  DetectorConfig d;
  if (rig.camera) {
    d.threshold_grey = rig.camera->threshold_grey;
    d.window_px = rig.camera->search_window_px;
  }
  return d;
}

}  // namespace smactl::runtime::camera
