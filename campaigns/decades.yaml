# Each packing against its own jamming point, over five decades (docs/protocol.md,
# "Quasistatic states"): N = 1024 at rho = 1.4 and 2.4, ten samples each, 16 states from
# delta_phi = 1e-6 to 1e-1. About 20 samples x 1 min on one core.
# Made with results version 2, whose defaults the quasistatic: keys below pin (bisection start,
# FIRE finish), so this file remakes the committed docs/reproduction/decades outputs; without
# them it runs version 3's growth start and Newton-verified minima (docs/protocol.md).
name: decades
output: results/decades
protocol: quasistatic
system: {n_particles: 1024}
grid:
  rho: [1.4, 2.4]
  seeds: {start: 1, stop: 10, step: 1}
  delta_phi: {start: 1.0e-6, stop: 0.1, num: 16, log: true}
quasistatic: {start: bisection, finish: fire}
