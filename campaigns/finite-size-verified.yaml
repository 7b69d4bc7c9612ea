# The finite-size study re-made with results version 3's verified minima (issue 32): the
# campaign of campaigns/finite-size.yaml (rho = 1.4, ten samples, 16 states from delta_phi =
# 1e-6 to 1e-1, growth start) with quasistatic.finish: newton, the default (every state and
# every jammed trial of the phi_J search finished by Newton to 1e-12 of the mean contact force
# and checked a minimum), and the report's own N = 32768 added.
# Made so far, with results version 3: N = 64 ... 8192 (docs/results/finite-size.md, "Re-made
# with verified minima"). Version 4 (0.5.0) changes the finish where Newton is stuck at an
# indefinite point (one state of N = 8192 failed so in version 3), so run ids stay but the
# numbers may not: to add N = 16384 and 32768 to this directory, re-make N <= 8192 with
# --force first (about 4 core-hours here) so that it holds one results version. At version
# 2's pace times the 2.0 measured at N = 8192, N = 16384 takes roughly 11 core-hours and
# N = 32768 40: a cluster's job (`jamsweep submit`).
#   jamsweep run campaigns/finite-size-verified.yaml -j 2 && jamsweep mechanics results/finite-size-verified -j 2
#   jamsweep reduce results/finite-size-verified --figures
name: finite-size-verified
output: results/finite-size-verified
protocol: quasistatic
grid:
  n_particles: [64, 128, 256, 512, 1024, 2048, 4096, 8192, 16384, 32768]
  rho: [1.4]
  seeds: {start: 1, stop: 10, step: 1}
  delta_phi: {start: 1.0e-6, stop: 0.1, num: 16, log: true}
