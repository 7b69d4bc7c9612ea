# Protocol map (docs/reproduction.md): stiffness axis, k_n = 1.0e5 (report 1e4); pressure is in units of k_n
# Per-sample phi_c by bisection on each sample's shared growth path:
#   jamsweep bisect campaigns/protocol-map/kn-1.0e5.yaml --resolution 2e-4
# The phi list is the bisection bracket (lowest: unjammed, highest: jammed). Every setting not
# named here is the report's (configs/example.yaml).
name: pm-kn-1.0e5
output: results/protocol-map/kn-1.0e5
system: {n_particles: 1024}
grid:
  rho: [1.4, 2.4]
  phi: [0.80, 0.88]
  seeds: [1, 2, 3, 4, 5]
contact: {k_n: 1.0e5}
