# Each packing against its own jamming point, over five decades (docs/protocol.md,
# "Quasistatic states"): N = 1024 at rho = 1.4 and 2.4, ten samples each, 16 states from
# delta_phi = 1e-6 to 1e-1. About 20 samples x 1 min on one core.
name: decades
output: results/decades
protocol: quasistatic
system: {n_particles: 1024}
grid:
  rho: [1.4, 2.4]
  seeds: {start: 1, stop: 10, step: 1}
  delta_phi: {start: 1.0e-6, stop: 0.1, num: 16, log: true}
