# Finite-size collapse (docs/protocol.md, "Quasistatic states"): the states of
# campaigns/decades.yaml at N = 4096, rho = 1.4. Reduce every N together for the collapse of
# N dZ against p N^2: copy results/decades*/runs/*.h5 of rho = 1.4 into one DIR/runs.
name: decades-N4096
output: results/decades-N4096
protocol: quasistatic
system: {n_particles: 4096}
grid:
  rho: [1.4]
  seeds: [1, 2, 3]
  delta_phi: {start: 1.0e-6, stop: 0.1, num: 16, log: true}
