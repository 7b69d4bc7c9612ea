# Protocol map (docs/reproduction.md): the report's settings at N = 16384, rho = 1.4: phi_c
# against N for its N -> infinity extrapolation (benchmarks/control_map.py).
#   jamsweep bisect campaigns/protocol-map/baseline-N16384.yaml --resolution 2e-4
name: pm-baseline-N16384
output: results/protocol-map/baseline-N16384
system: {n_particles: 16384}
grid:
  rho: [1.4]
  phi: [0.80, 0.88]
  seeds: [1, 2]

