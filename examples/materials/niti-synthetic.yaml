# Synthetic test material (docs/identification.md): niti-default's loop vertices perturbed by 3-5 %, then
# validated with `smactl material check`. Factors on (strain at 50 C, strain slope, stress at
# 50 C, stress slope): af (1.04, 1.03, 0.96, 1.04), ms (0.97, 0.96, 1.05, 0.97),
# mf (1.02, 1.04, 1.03, 0.96), as (0.96, 0.97, 0.97, 1.03). It is the truth behind
# examples/logs/tensile-*.csv (scripts/make-synthetic-logs.sh); `smactl identify tensile`
# should recover it.
format: smactl-material/1
name: niti-synthetic
temperature_range_C: [20, 100]
e_a_per_K: [0.000421421055279, -2.86402658928e-05, -0.000122128344812, 5.02387089162e-05]
e_b: [-0.0149335773599, 0.00780665693375, 0.0413012614582, -0.000489001917629]
p_a_MPa_per_K: [9.91169764907, -0.66713349561, -0.306960462788, 0.0143843664457]
p_b_MPa: [-344.53622405, 192.375068418, 90.5374456306, -6.37476658343]
