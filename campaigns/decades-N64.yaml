# Finite-size collapse (docs/protocol.md, "Quasistatic states"): the states of
# campaigns/decades.yaml at N = 64, rho = 1.4. After `jamsweep reduce` of each,
# `python benchmarks/collapse.py results/decades-N* results/decades --rho 1.4` collapses them.
name: decades-N64
output: results/decades-N64
protocol: quasistatic
system: {n_particles: 64}
grid:
  rho: [1.4]
  seeds: {start: 1, stop: 10, step: 1}
  delta_phi: {start: 1.0e-6, stop: 0.1, num: 16, log: true}
