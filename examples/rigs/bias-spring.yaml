# Case 2 of the thesis (§3.3, Table 3.4): a NiTi wire pulling against a pre-tensioned helical
# spring (eq. 3.11-3.13). q = l - l_ref of the wire (mm).
format: smactl-rig/1
name: bias-spring
type: bias-spring
description: Bias-spring SMA actuator (thesis §3.3, Table 3.4)
material: niti-default
ambient_C: 22
sample_rate_Hz: 20
internal_step_s: 0.0001       # resonances 230-360 rad/s
wire:
  l_ref_mm: 209               # Table 3.4
  area_mm2: 0.06              # same wire as §3.2
  tau_s: 4.0                  # assumed as Table 3.3 (same wire in air)
  c_K_per_A2: 250             # assumed as Table 3.3
mechanics:
  mass_kg: 0.080              # Table 3.4: celeron block, traverse bar and LVDT core
  damping_N_s_per_m: 10       # Table 3.4
spring:
  stiffness_N_per_m: 3650     # Table 3.4 / §3.3 (in practice; designed 3800)
  pretension_mm: 10.1         # §3.3 (in practice; designed 9.6)
limits:
  max_current_A: 1.0
  max_temperature_C: 100
  max_heating_rate_K_per_s: 60
da:
  resolution_A: 0.0005
sensors:
  q: {resolution_mm: 0.006, noise_mm: 0.002}
pi:
  # smactl tune --method gain-margin (gain margin 2.5, ti = tau, §3.3.1); the thesis calculated
  # 9400 / 4.0 and used 2000 / 1.0 (Table 3.4)
  wire: {kp_A2_per_m: 6497, ti_s: 4}
mismatch:
  seed: 2
  ambient_offset_K: 1.0
  tau_scale: 1.1
  c_scale: 0.95
  transformation_stress_offset_MPa: 5
assumptions:
  - "tau and c as for the wire of Table 3.3 (Table 3.4 does not list them)"
  - "sensor noise 2 um; limits beyond I_max and the mismatch values are not in the thesis"
