# Protocol map (docs/reproduction.md): eta_n = 0.1 with every relax time scaled by m/eta_n (x10): is hybrid still in the damped basin?
# (compare eta-0.1.yaml at rho = 1.4).
# Per-sample phi_c by bisection on each sample's shared growth path:
#   jamsweep bisect campaigns/protocol-map/eta-0.1-scaled.yaml --resolution 2e-4
# The phi list is the bisection bracket (lowest: unjammed, highest: jammed). Every setting not
# named here is the report's (configs/example.yaml).
name: pm-eta-0.1-scaled
output: results/protocol-map/eta-0.1-scaled
system: {n_particles: 1024}
grid:
  rho: [1.4]            # rho = 1.4 only: ten times the relaxation cost of eta-0.1.yaml
  phi: [0.80, 0.88]
  seeds: [1, 2, 3, 4, 5]
contact: {eta_n: 0.1}
relax: {damped_time: 160.0, unjammed_min_time: 160.0, unjammed_window: 50.0}
