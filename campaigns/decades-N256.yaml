# Finite-size collapse (docs/protocol.md, "Quasistatic states"): the states of
# campaigns/decades.yaml at N = 256, rho = 1.4. Reduce every N together for the collapse of
# N dZ against p N^2: copy results/decades*/runs/*.h5 of rho = 1.4 into one DIR/runs.
name: decades-N256
output: results/decades-N256
protocol: quasistatic
system: {n_particles: 256}
grid:
  rho: [1.4]
  seeds: {start: 1, stop: 10, step: 1}
  delta_phi: {start: 1.0e-6, stop: 0.1, num: 16, log: true}
