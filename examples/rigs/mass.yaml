# Case 1 of the thesis (§3.2, Table 3.3): a 1.63 kg mass hanging on a NiTi wire. The mass keeps
# the wire fully martensitic at room temperature; heating lifts it. q = l - l_ref, the wire's
# elongation (mm), positive down.
format: smactl-rig/1
name: mass
type: mass
description: Mass of 1.63 kg on a NiTi wire (thesis §3.2, Table 3.3)
material: niti-default
ambient_C: 22                 # Table 3.3
sample_rate_Hz: 20            # Table 3.3 (f_s)
internal_step_s: 0.0001       # plant step: response within 2 um of the converged one
wire:
  l_ref_mm: 178.5             # Table 3.3
  area_mm2: 0.06              # Table 3.3
  tau_s: 4.0                  # Table 3.3
  c_K_per_A2: 250             # Table 3.3
mechanics:
  mass_kg: 1.63               # Table 3.3
  damping_N_s_per_m: 7        # Table 3.3 (free elastic vibration)
limits:
  max_current_A: 1.0          # Table 3.3 (I_max)
  max_temperature_C: 100      # top of the material's validated range
  max_heating_rate_K_per_s: 60  # c I_max^2 / tau = 62.5 K/s: the amplifier's own limit
da:
  resolution_A: 0.0005        # §3.2.1: 0.5 mA
sensors:
  q: {resolution_mm: 0.006, noise_mm: 0.002}   # §3.2.1: 12-bit LVDT, 6 um; noise assumed
pi:
  # smactl tune --method gain-margin --rig mass: gain margin 2.5 on the transformation model of
  # this rig's material, ti = tau (the thesis's procedure, §3.2.1). The thesis calculated 72 / 4.0
  # for its wire and used 800 / 1.0 on the hardware (Table 3.3); 800 limit-cycles on this plant.
  wire: {kp_A2_per_m: 36.17, ti_s: 4}
mismatch:
  seed: 1
  ambient_offset_K: 1.0
  tau_scale: 1.1
  c_scale: 0.95
  transformation_stress_offset_MPa: 5
daq:
  # smactl run --daq comedi: the card's channels and scaling (docs/runtime.md). The thesis does not
  # give its wiring: these are placeholders to adapt to the lab's card, LVDT and amplifier.
  device: /dev/comedi0
  inputs:
    q: {subdevice: 0, channel: 0, range: 0, aref: ground, offset_mm: 0, mm_per_V: 2.5, valid_mm: [-2, 25]}
  outputs:
    wire: {subdevice: 1, channel: 0, range: 0, aref: ground, offset_A: 0, A_per_V: 0.1}
assumptions:
  - "sensor noise 2 um (the thesis gives only the 6 um resolution)"
  - "max_temperature_C and max_heating_rate_K_per_s are not in the thesis"
  - "the mismatch values are illustrative: the thesis does not quantify its model error"
