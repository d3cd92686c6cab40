# Case 3 of the thesis (§3.4, Table 3.5) with one amplifier per wire instead of the thesis's one
# amplifier whose sign picks the heated wire (eq. 3.15): channels wire1 and wire2, both of which
# may be heated at once (smactl schedule --method ipopt may pre-heat the antagonist). Everything
# else is the built-in rig 'differential'. Wire 1 is above the block, wire 2
# below; q = l_1 - l_ref of wire 1 (mm). Both wires pre-strained to m = 0.5 before installation.
format: smactl-rig/1
name: differential-per-wire
type: differential
amplifier: per-wire          # one amplifier per wire: both wires may be heated at once
description: Differential two-wire SMA actuator (thesis §3.4, Table 3.5)
material: niti-default
ambient_C: 22
sample_rate_Hz: 20
internal_step_s: 0.0001
wire:
  l_ref_mm: 209               # assumption: same wire length as the bias-spring rig
  area_mm2: 0.06
  tau_s: 4.0
  c_K_per_A2: 250
mechanics:
  mass_kg: 0.080              # assumption: the bias-spring rig's block, spring replaced by wire 2
  damping_N_s_per_m: 10
prestrain:
  martensite_fraction: 0.5    # §3.4
limits:
  max_current_A: 1.0
  max_temperature_C: 100
  max_heating_rate_K_per_s: 60
da:
  resolution_A: 0.0005
sensors:
  q: {resolution_mm: 0.006, noise_mm: 0.002}
pi:
  # smactl tune --method gain-margin (gain margin 2.5, ti = tau, §3.4.2); the thesis calculated
  # 3400 / 4.0 and used 3000 / 3.8 (Table 3.5)
  # the pair has one PI on the signed input (wire 1 positive), with the single amplifier's
  # gains; its feedback takes current from the antagonist first (docs/runtime.md)
  wire1: {kp_A2_per_m: 1799, ti_s: 4}
mismatch:
  seed: 3
  ambient_offset_K: 1.0
  tau_rel_sigma: 0.05
  c_rel_sigma: 0.05
  transformation_stress_offset_MPa: 5
  prestrain_sigma: 0.001
daq:
  # smactl run --daq comedi: the card's channels and scaling (docs/runtime.md). The thesis does not
  # give its wiring: these are placeholders to adapt to the lab's card, LVDT and amplifier.
  device: /dev/comedi0
  inputs:
    q: {subdevice: 0, channel: 0, range: 0, aref: ground, offset_mm: 0, mm_per_V: 2.5, valid_mm: [-2, 25]}
  outputs:
    wire1: {subdevice: 1, channel: 0, range: 0, aref: ground, offset_A: 0, A_per_V: 0.1}
    wire2: {subdevice: 1, channel: 1, range: 0, aref: ground, offset_A: 0, A_per_V: 0.1}
assumptions:
  - "wire length 209 mm and the 80 g block of the bias-spring rig (Table 3.5 gives neither)"
  - "tau and c as for the wire of Table 3.3"
  - "sensor noise 2 um; limits beyond I_max and the mismatch values are not in the thesis"
