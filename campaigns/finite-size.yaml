# The finite-size study (issue: a finite-size study to N = 16384): rho = 1.4, N = 64 ... 16384,
# ten samples each, 16 states from delta_phi = 1e-6 to 1e-1, each against its own phi_J. The
# start packing is one growth run minimised by FIRE (quasistatic.start: growth, docs/protocol.md): a
# start bisection costs 6-11 growth runs a sample, out of reach at N = 16384 on one machine.
# Made with results version 2's FIRE finish, pinned below (finish: fire) so that this file
# remakes the committed outputs; version 3's default, finish: newton, is not yet re-made here.
# The plateau of N dZ (p N^2 / k_n < 0.1) is reached only up to N ~ 512 at delta_phi >= 1e-6:
# above, the collapse has its square-root branch only (the pooled fit has both).
#   jamsweep run campaigns/finite-size.yaml -j 2 && jamsweep mechanics results/finite-size -j 2
#   jamsweep reduce results/finite-size --figures
name: finite-size
output: results/finite-size
protocol: quasistatic
grid:
  n_particles: [64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384]
  rho: [1.4]
  seeds: {start: 1, stop: 10, step: 1}
  delta_phi: {start: 1.0e-6, stop: 0.1, num: 16, log: true}
quasistatic:
  start: growth
  finish: fire
