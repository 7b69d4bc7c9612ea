# Protocol map (docs/reproduction.md): growth-rate axis, g_r = 0.01 (report 0.04)
# Per-sample phi_c by bisection on each sample's shared growth path:
#   jamsweep bisect campaigns/protocol-map/growth-0.01.yaml --resolution 2e-4
# The phi list is the bisection bracket (lowest: unjammed, highest: jammed). Every setting not
# named here is the report's (configs/example.yaml).
name: pm-growth-0.01
output: results/protocol-map/growth-0.01
system: {n_particles: 1024}
grid:
  rho: [1.4, 2.4]
  phi: [0.80, 0.88]
  seeds: [1, 2, 3, 4, 5]
growth: {rate: 0.01}
