# Protocol map (docs/reproduction.md): initial diameter fraction f = 0.9 (report 0.7; phi(0) = f^2 phi)
# Per-sample phi_c by bisection on each sample's shared growth path:
#   jamsweep bisect campaigns/protocol-map/init-fraction-0.9.yaml --resolution 2e-4
# The phi list is the bisection bracket (lowest: unjammed, highest: jammed). Every setting not
# named here is the report's (configs/example.yaml).
name: pm-init-fraction-0.9
output: results/protocol-map/init-fraction-0.9
system: {n_particles: 1024}
grid:
  rho: [1.4, 2.4]
  phi: [0.80, 0.88]
  seeds: [1, 2, 3, 4, 5]
# RSA cannot place the disks at phi(0) = 0.81 phi (above its limit, ~0.55): uniform positions
# with overlaps instead; compare init-random.yaml (f = 0.7, random) for the effect of f alone.
growth: {initial_fraction: 0.9, init: random}
