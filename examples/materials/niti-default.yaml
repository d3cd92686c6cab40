# Made by: smactl material fit-thesis -o examples/materials/niti-default.yaml --evaluations 120000
# objective 1.10856 after 80935 evaluations
format: smactl-material/1
name: niti-default
temperature_range_C: [20, 100]
e_a_per_K: [0.000409146655611, 0, -0.000100597469562, 0]
e_b: [-0.0145559141228, 0.00699767313933, 0.0421829544263, -0.00129737197175]
p_a_MPa_per_K: [9.53047850872, 0, -0.205490949224, 0]
p_b_MPa: [-319.181572932, 137.959601821, 86.1673299005, -2.65014815142]
