# Protocol map (docs/reproduction.md): dissipation axis, eta_n = 0.3 (relax times left in t_u of eta_n = 1)
# Per-sample phi_c by bisection on each sample's shared growth path:
#   jamsweep bisect campaigns/protocol-map/eta-0.3.yaml --resolution 2e-4
# The phi list is the bisection bracket (lowest: unjammed, highest: jammed). Every setting not
# named here is the report's (configs/example.yaml).
name: pm-eta-0.3
output: results/protocol-map/eta-0.3
system: {n_particles: 1024}
grid:
  rho: [1.4, 2.4]
  phi: [0.80, 0.88]
  seeds: [1, 2, 3, 4, 5]
contact: {eta_n: 0.3}
