# The small default campaign of `make demo`: 16 runs of N = 256, a couple of minutes on 2 cores.
name: demo
output: results/demo
system: {n_particles: 256}
grid:
  rho: [1.4]
  phi: {start: 0.80, stop: 0.88, num: 8}
  seeds: [1, 2]
relax:
  method: hybrid        # damped phase (fixes the basin) + FIRE; see docs/protocol.md
