# Finite-size collapse (docs/protocol.md, "Quasistatic states"): the states of
# campaigns/decades.yaml at N = 2048, rho = 1.4. After `jamsweep reduce` of each,
# `python benchmarks/collapse.py results/decades-N* results/decades --rho 1.4` collapses them.
name: decades-N2048
output: results/decades-N2048
protocol: quasistatic
system: {n_particles: 2048}
grid:
  rho: [1.4]
  seeds: {start: 1, stop: 5, step: 1}
  delta_phi: {start: 1.0e-6, stop: 0.1, num: 16, log: true}
