# The report's protocol (independent growth per phi, damped relaxation to K_p < 1e-10) on the
# part of campaigns/laptop.yaml that decides phi_c: rho 1.4 and 2.4, the 17 dense phi values
# 0.8365 ... 0.8605 around the jamming point, the same five samples. Same numbers as the laptop
# campaign otherwise, so each run here has a twin there (same rho, phi, seed, growth path) and
# the two protocols compare run by run. The whole laptop grid under this protocol would take
# about 7 core-hours (damped runs median 16 s unjammed, 55-90 s jammed, docs/accuracy.md);
# this subset about 2. README "Against the report's protocol" quotes it.
name: laptop-damped
output: results/laptop-damped
system: {n_particles: 1024}
grid:
  rho: [1.4, 2.4]
  phi: {start: 0.8365, stop: 0.8605, step: 0.0015}
  seeds: [1, 2, 3, 4, 5]
relax:
  method: damped        # the report's: damped MD until K_p < 1e-10
