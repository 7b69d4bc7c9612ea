# The report's campaign (seed report, Sec. III-IV): N = 32768, rho = 1.2 ... 2.4, 0.8 <= phi <= 0.9,
# with the report's protocol (damped relaxation to K_p < 1e-10, k_n = 1e4, g_r = 0.04,
# h = t_c / 100, phi(0) = 0.49 phi). Meant for a cluster: `jamsweep plan` prints its cost and
# `jamsweep submit campaigns/seed-2012.yaml` writes the SLURM array.
# Not stated in the report, chosen here: 4 samples (seeds) per rho, and the phi grid: sparse far
# from phi_c, step 2e-4 over 0.836 <= phi <= 0.870 where phi_c(rho) lies at this N (the report's
# Eq. 8 gives 0.846 ... 0.862; smaller systems jam a little lower), so that each sample's
# phi_c is bracketed to 2e-4 and delta_phi reaches down to ~1e-4 on the grid alone.
name: seed-2012
output: results/seed-2012
system: {n_particles: 32768}
grid:
  rho: {start: 1.2, stop: 2.4, step: 0.2}
  phi:
    - {start: 0.800, stop: 0.830, step: 0.01}
    - {start: 0.836, stop: 0.870, step: 0.0002}
    - {start: 0.875, stop: 0.900, step: 0.005}
  seeds: [1, 2, 3, 4]
relax:
  method: damped        # the report's protocol (docs/protocol.md)
