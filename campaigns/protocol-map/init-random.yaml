# Protocol map (docs/reproduction.md): initial positions uniform with overlaps (init: random) instead of rsa
# Per-sample phi_c by bisection on each sample's shared growth path:
#   jamsweep bisect campaigns/protocol-map/init-random.yaml --resolution 2e-4
# The phi list is the bisection bracket (lowest: unjammed, highest: jammed). Every setting not
# named here is the report's (configs/example.yaml).
name: pm-init-random
output: results/protocol-map/init-random
system: {n_particles: 1024}
grid:
  rho: [1.4, 2.4]
  phi: [0.80, 0.88]
  seeds: [1, 2, 3, 4, 5]
growth: {init: random}
