# Protocol map (docs/reproduction.md): eta_n = 0.01 (the setting closest to Eq. 8 at N = 1024)
# at N = 16384, rho = 1.4: does the remaining gap close with system size (the report has 32768)?
#   jamsweep bisect campaigns/protocol-map/eta-0.01-N16384.yaml --resolution 2e-4
name: pm-eta-0.01-N16384
output: results/protocol-map/eta-0.01-N16384
system: {n_particles: 16384}
grid:
  rho: [1.4]
  phi: [0.80, 0.88]
  seeds: [1]
contact: {eta_n: 0.01}
