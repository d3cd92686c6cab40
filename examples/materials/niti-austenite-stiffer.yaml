# Made by: smactl material fit-thesis -o examples/materials/niti-austenite-stiffer.yaml --evaluations 120000 --austenite-stiffer
# objective 1.11246 after 77749 evaluations
format: smactl-material/1
name: niti-austenite-stiffer
temperature_range_C: [20, 100]
e_a_per_K: [0.000365353733542, 0, -3.15852541604e-13, 0]
e_b: [-0.0127750816652, 0.00601303676836, 0.0387151177624, -4.71288286175e-12]
p_a_MPa_per_K: [9.85959044246, 0, -6.47520646453e-10, 0]
p_b_MPa: [-326.10021085, 138.59347451, 79.7331949177, -9.56586003304e-09]
