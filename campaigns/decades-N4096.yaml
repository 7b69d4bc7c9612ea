# Finite-size collapse (docs/protocol.md, "Quasistatic states"): the states of
# campaigns/decades.yaml at N = 4096, rho = 1.4. After `jamsweep reduce` of each,
# `python benchmarks/collapse.py results/decades-N* results/decades --rho 1.4` collapses them.
name: decades-N4096
output: results/decades-N4096
protocol: quasistatic
system: {n_particles: 4096}
grid:
  rho: [1.4]
  seeds: [1, 2, 3]
  delta_phi: {start: 1.0e-6, stop: 0.1, num: 16, log: true}
