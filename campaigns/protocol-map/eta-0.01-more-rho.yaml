# Protocol map (docs/reproduction.md): eta_n = 0.01, the nearly elastic limit and the setting
# closest to the report's Eq. 8 on rho = 1.4 and 2.4 (eta-0.01.yaml), at the other two size
# ratios, so that its Eq. 8 weights come from all four rho.
#   jamsweep bisect campaigns/protocol-map/eta-0.01-more-rho.yaml --resolution 2e-4
name: pm-eta-0.01-more-rho
output: results/protocol-map/eta-0.01-more-rho
system: {n_particles: 1024}
grid:
  rho: [1.2, 1.8]
  phi: [0.80, 0.88]
  seeds: [1, 2, 3, 4, 5]
contact: {eta_n: 0.01}
