# Protocol map (docs/reproduction.md): the report's settings at N = 4096, rho = 1.4: phi_c
# against N for its N -> infinity extrapolation (benchmarks/control_map.py).
#   jamsweep bisect campaigns/protocol-map/baseline-N4096.yaml --resolution 2e-4
name: pm-baseline-N4096
output: results/protocol-map/baseline-N4096
system: {n_particles: 4096}
grid:
  rho: [1.4]
  phi: [0.80, 0.88]
  seeds: [1, 2, 3, 4, 5]

