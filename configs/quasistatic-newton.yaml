# Quasistatic chains with the Newton finish (docs/guide/quasistatic.md, docs/bench/newton.md):
# five samples at N = 1024, sixteen states from 1e-6 to 0.1 above each one's phi_J, about
# 1.5 minutes on one core.
name: quasistatic-newton
output: results/quasistatic-newton
protocol: quasistatic
system: {n_particles: 1024}
grid: {rho: [1.4], seeds: [1, 2, 3, 4, 5], delta_phi: {start: 1.0e-6, stop: 0.1, num: 16, log: true}}
quasistatic: {start: growth, finish: newton}
