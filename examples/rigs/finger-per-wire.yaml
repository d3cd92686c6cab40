# The two-link robotic finger of thesis chapter 4 (Table 4.7, App. A): each joint driven by a
# differential pair of NiTi wires over a 3 mm pulley (eq. 4.1, 4.7); counterbalance masses 3, 4.
# Outputs: joint angles phi1, phi2 (rad); phi = 0 points a link straight up.
# This file: the built-in rig 'finger' with one amplifier per wire instead of one per joint
# (channels joint1_pos, joint1_neg, joint2_pos, joint2_neg; each joint's pair has one PI).
format: smactl-rig/1
name: finger-per-wire
type: finger
amplifier: per-wire            # one amplifier per wire: both wires of a joint may be heated at once
description: Two-link SMA-driven robotic finger (thesis ch. 4, Table 4.7)
material: niti-default
ambient_C: 22
sample_rate_Hz: 20
internal_step_s: 0.0005
wire:
  area_mm2: 0.06              # assumption: the wire of chapter 3
  tau_s: 4.0                  # assumption: as Table 3.3
  c_K_per_A2: 250             # assumption: as Table 3.3
prestrain:
  martensite_fraction: 0.5    # as the differential actuator (§3.4); zero force at phi_m
finger:                       # Table 4.7
  L0_mm: 80.0
  L1_mm: 77.0
  L2_mm: 85.0
  Lc1_mm: 46.1
  Lc2_mm: 31.5
  M1_g: 31.5
  M2_g: 20.7
  J1_kg_m2: 1.556e-5
  J2_kg_m2: 1.246e-5
  L3_mm: 44.0
  L4_mm: 44.0
  M3_g: 95.2
  M4_g: 14.8
  J3_kg_m2: 0.685e-5
  J4_kg_m2: 0.0185e-5
  pulley_radius_mm: 3.0
  phi_m_deg: [45, 45]
  wire_length_mm: 209         # assumption: l_m, not in the thesis (see assumptions)
  damping_ratio: [0.08, 0.09] # §4.2 impulse response
limits:
  max_current_A: 1.0
  max_temperature_C: 100
  max_heating_rate_K_per_s: 60
da:
  resolution_A: 0.0005
sensors:
  phi1: {resolution_rad: 7.6e-4, noise_rad: 2.0e-4}   # §4.3 potentiometers
  phi2: {resolution_rad: 7.2e-4, noise_rad: 2.0e-4}
pi:
  # smactl tune --method gain-margin (gain margin 2.5, ti = tau, §4.5.2); the thesis calculated
  # 0.14 / 0.5 and used 1.0 / 2.0 with ti 1.0 (Table 4.8)
  joint1_pos: {kp_A2_per_rad: 0.1035, ti_s: 4}
  joint2_pos: {kp_A2_per_rad: 0.346, ti_s: 4}
mismatch:
  seed: 4
  ambient_offset_K: 1.0
  tau_rel_sigma: 0.05
  c_rel_sigma: 0.08
  transformation_stress_offset_MPa: 5
  prestrain_sigma: 0.001
assumptions:
  - "wire half length l_m = 209 mm (not in the thesis), the wire length of chapter 3: the thesis's own K_p, bandwidths and resonances of §4.5.2 all imply a joint stiffness of 0.0152 N m/rad, i.e. l_m of about 206 mm with Table 3.2's moduli (docs/tuning.md), and with it the +-20 deg range of cold initial states of §4.6 is +-0.5 % of strain"
  - "wire cross-section, tau and c as for the wire of chapter 3"
  - "both wires of a joint pre-strained to m = 0.5 and installed at zero force at phi_m"
  - "potentiometer noise 2e-4 rad (the thesis gives only the resolutions)"
  - "viscous joint damping from the measured damping ratios 0.08 / 0.09 at the elastic stiffness of the rest state"
