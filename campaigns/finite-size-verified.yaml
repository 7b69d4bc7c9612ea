# The finite-size study re-made with results version 3's verified minima (issue 32): the
# campaign of campaigns/finite-size.yaml (rho = 1.4, ten samples, 16 states from delta_phi =
# 1e-6 to 1e-1, growth start) with quasistatic.finish: newton, the default (every state and
# every jammed trial of the phi_J search finished by Newton to 1e-12 of the mean contact force
# and checked a minimum), and the report's own N = 32768 added.
# Made so far: N = 64 ... 2048 (docs/results/finite-size.md, "Re-made with verified minima");
# N >= 4096 is not run yet: at version 2's pace N = 16384 alone took 5.5 core-hours and
# N = 32768 would add about 20.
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
