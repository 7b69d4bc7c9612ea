# Finite-size check of phi_c at rho = 1.4 (README, reproduction): the laptop campaign's grid
# near phi_c and seeds, at N = 2048. Compare with campaigns/laptop.yaml (N = 1024).
name: finite-size-N2048
output: results/finite-size-N2048
system: {n_particles: 2048}
grid:
  rho: [1.4]
  phi: [0.830, {start: 0.8350, stop: 0.8530, step: 0.0015}, 0.860, 0.870]
  seeds: [1, 2, 3, 4, 5]
relax:
  method: hybrid
