# The laptop campaign (campaigns/laptop.yaml: independent growth, z-jump phi_c) at eta_n = 0.01,
# the nearly elastic limit, which comes closest to the report's Eq. 8 in the protocol map
# (docs/reproduction.md). rho = 1.4 and 2.4 only (half the laptop grid, ~25 core-minutes), so
# that the report's other numbers (exponents, amplitudes, eta+, <delta>_G slope, P(f*)) can be
# put beside the default's.
#   jamsweep run campaigns/laptop-eta-0.01.yaml && jamsweep reduce results/laptop-eta-0.01
name: laptop-eta-0.01
output: results/laptop-eta-0.01
system: {n_particles: 1024}
grid:
  rho: [1.4, 2.4]
  phi: [0.800, 0.810, 0.820, 0.825, 0.830,
        0.8350, 0.8365, 0.8380, 0.8395, 0.8410, 0.8425, 0.8440, 0.8455, 0.8470, 0.8485, 0.8500,
        0.8515, 0.8530, 0.8545, 0.8560, 0.8575, 0.8590, 0.8605, 0.8620, 0.8635, 0.8650,
        0.870, 0.875, 0.880, 0.890, 0.900]
  seeds: [1, 2, 3, 4, 5]
contact: {eta_n: 0.01}
relax:
  method: hybrid
