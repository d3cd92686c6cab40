# The SMA-polypropylene cantilever beam of thesis §5.3 (Table 5.9): two NiTi strips near the
# top surface and two near the bottom, each pair in series on one side of a signed channel
# (positive: top wires, bends up). 2D thermal FEM of the cross-section (5.17-5.28) and the
# moment balance 5.33 for the (uniform) curvature.
format: smactl-rig/1
name: beam
type: beam
description: SMA-polypropylene cantilever beam (thesis §5.3, Table 5.9)
material: niti-default
ambient_C: 22
sample_rate_Hz: 20
prestrain:
  strain: 0.022               # §5.3: wires stretched to 2.2 % before embedding
beam:
  width_mm: 8.5               # §5.3
  thickness_mm: 1.6
  length_mm: 166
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
sensors:
  curvature: {noise_per_m: 1.7e-4}   # §5.5.2 camera
pi:
  beam: {kp_A2_m: 20, ti_s: 140}     # Table 5.11
mismatch:
  seed: 5
  ambient_offset_K: 1.0
  heat_transfer_scale: 1.1
  transformation_stress_offset_MPa: 5
  prestrain_sigma: 0.001
assumptions:
  - "wire centres at |x| = W/4 (the thesis shows but does not dimension their position)"
  - "matrix thermal expansion neglected, as in 5.33"
  - "I_max 1 A and max_temperature_C 90 are not in the thesis"
