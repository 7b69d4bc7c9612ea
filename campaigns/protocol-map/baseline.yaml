# Protocol map (docs/reproduction.md): the report's settings as written (eta_n = 1, k_n = 1e4, g_r = 0.04, f = 0.7, rsa), all four rho
# Per-sample phi_c by bisection on each sample's shared growth path:
#   jamsweep bisect campaigns/protocol-map/baseline.yaml --resolution 2e-4
# The phi list is the bisection bracket (lowest: unjammed, highest: jammed). Every setting not
# named here is the report's (configs/example.yaml).
name: pm-baseline
output: results/protocol-map/baseline
system: {n_particles: 1024}
grid:
  rho: [1.2, 1.4, 1.8, 2.4]
  phi: [0.80, 0.88]
  seeds: [1, 2, 3, 4, 5]

