# The SMA composite frame of thesis §5.5: four SMA-PP beams (the cross-section of §5.3) forming a
# square, clamped at one corner; the corners are thermally independent and the beams load each
# other only by moments, so each beam is its own FEM + moment balance. One signed channel per
# beam (positive: top wires). Outputs: the four curvatures (1/m), Table 5.10 numbering.
format: smactl-rig/1
name: frame
type: frame
description: Frame of four SMA-PP beams clamped at one corner (thesis §5.5, Tables 5.10-5.11)
material: niti-default
ambient_C: 22
sample_rate_Hz: 20
prestrain:
  strain: 0.022               # §5.3: wires stretched to 2.2 % before embedding
beam:
  width_mm: 8.5               # §5.3
  thickness_mm: 1.6
  length_mm: 105             # §5.5: 105 mm between the corner markers of a side
  wire_width_mm: 0.6          # §5.3: 0.1 x 0.6 mm^2 strips
  wire_thickness_mm: 0.1
  wire_offset_mm: 0.7         # d
  wire_centre_x_mm: 2.125     # assumption: each wire centred in its half of the width
  matrix_modulus_GPa: 1.5     # Table 5.9
  matrix: {density_kg_per_m3: 900, specific_heat_J_per_kgK: 2500, conductivity_W_per_mK: 0.15}
  wire: {density_kg_per_m3: 6700, specific_heat_J_per_kgK: 530, conductivity_W_per_mK: 56,
         resistivity_ohm_m: 1.5e-6}
  heat_transfer_W_per_m2K: 22 # §5.3.2
  mesh_refinement: 2
  thermal_step_s: 0.01        # implicit Euler (5.28); the thesis's increments were 1/50 s
limits:
  max_current_A: 1.0
  max_temperature_C: 90       # polypropylene softens above ~100 C
  max_heating_rate_K_per_s: 60
  max_sustained_current_A: 0.7  # §6: the PP "melted at higher currents" than 0.7 A held for long
da:
  resolution_A: 0.0005
sensors:                             # §5.5.2 camera: sigma 1.7e-4 1/m per beam
  curvature1: {noise_per_m: 1.7e-4}
  curvature2: {noise_per_m: 1.7e-4}
  curvature3: {noise_per_m: 1.7e-4}
  curvature4: {noise_per_m: 1.7e-4}
pi:                                  # Table 5.11, equal for all beams
  beam1: {kp_A2_m: 20, ti_s: 140}
  beam2: {kp_A2_m: 20, ti_s: 140}
  beam3: {kp_A2_m: 20, ti_s: 140}
  beam4: {kp_A2_m: 20, ti_s: 140}
mismatch:
  seed: 6
  ambient_offset_K: 1.0
  heat_transfer_scale: 1.1
  transformation_stress_offset_MPa: 5
  prestrain_sigma: 0.001
camera:                       # §5.5.1-5.5.2, Figures 5.13-5.15: direct view and mirror view
  distance_S_mm: 1730         # S, lens to the origin O (5.36)
  lens_to_ccd_B_mm: 50        # B, lens to the CCD plane (5.36)
  pixel_size_um: 11           # d_p (5.41)
  image_width_px: 512         # §5.5.1: 512 x 512 pixels
  image_height_px: 512
  principal_point_px: [256, 256]  # assumption: optical axis at the image centre
  frame_angle_deg: 45         # frame plane to the optical axis (5.39)
  marker_diameter_mm: 7.0     # d_m (5.41); markers every 52.5 mm = beam.length_mm / 2
  frame_offset_mm: 12         # assumption: near edge of the frame 12 mm from the mirror
  frame_height_mm: 0          # assumption: frame centred on the optical axis
  threshold_grey: 127         # §5.5.1: marker = grey 0..128 on the thesis's inverted scale
  search_window_px: 41        # assumption: marker image (~19 px) + 11 px of motion per frame
assumptions:
  - "the frame beams have the cantilever's cross-section (§5.5 builds the frame from such beams)"
  - "wire centres at |x| = W/4 (the thesis shows but does not dimension their position)"
  - "matrix thermal expansion neglected, as in 5.33"
  - "I_max 1 A and max_temperature_C 90 are not in the thesis"
  - "camera: O lies on the mirror (the plane P1 + P2 = 0 that makes 5.36 exact), the frame stands perpendicular to it 12 mm away, centred on the optical axis; its clamped corner (marker 1) is the lower corner next to the mirror (Figure 5.12 is not in the text)"
  - "camera: markers are flat discs on the frame (their images are ellipses at 45 deg); grey levels, noise and search window are not in the thesis (docs/camera.md)"
