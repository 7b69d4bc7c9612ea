# The small default campaign of `make demo`: 44 runs of N = 512 across the jamming point at two
# size ratios, about a minute on 2 cores.
name: demo
output: results/demo
system: {n_particles: 512}
grid:
  rho: [1.4, 2.4]
  phi: {start: 0.83, stop: 0.88, step: 0.005}
  seeds: [1, 2]
relax:
  method: hybrid        # damped phase (fixes the basin) + FIRE; see docs/protocol.md
