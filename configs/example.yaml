# Every key jamsweep accepts, with its default and meaning. Units are the report's reduced units
# (Sec. III B): m_u = m_L(t_0), l_u = sigma_L(t_0), t_u = m_u / eta_n (docs/physics.md section 2).
name: campaign                  # label used in logs and file names
output: results/campaign        # run directory
protocol: independent           # independent (each phi grows from its own phi(0), the report's)
                                # | shared-growth (one growth per sample, each phi branches off)
                                # | quasistatic (each sample's own phi_J, states at phi_J + delta_phi)
system:
  n_particles: 1024             # N, even: a 50:50 mixture of large (sigma = 1) and small (1/rho)
grid:                           # each axis: a list, or {start, stop, num [, log: true]} / {start, stop, step}
  rho: [1.4]                    # size ratio sigma_L / sigma_S, >= 1
  phi: [0.86]                   # target area fraction, 0 < phi < 1
  seeds: [1]                    # replicas; a sample is (rho, seed, N, init)
  delta_phi: null               # quasistatic only, instead of phi: e.g. {start: 1.0e-6, stop: 0.1, num: 16, log: true}
  n_particles: null             # N as an axis, e.g. [256, 1024, 4096], instead of system.n_particles
contact:
  k_n: 1.0e4                    # spring constant (Eq. 1), m_u / t_u^2
  eta_n: 1.0                    # dashpot coefficient (Eq. 1), m_u / t_u; 0 = elastic
growth:
  rate: 0.04                    # g_r of Eq. 2, 1 / t_u
  initial_fraction: 0.7         # sigma_i(0) / sigma_i(t_0); phi(0) = 0.49 phi
  init: rsa                     # rsa (no overlaps at sigma(0)) | random (uniform, overlaps)
integration:
  dt_fraction: 0.01             # h / t_c(S-S) (Eq. 5); the report uses 1/100
  skin: 0.2                     # Verlet-list skin, l_u
  check_interval: 100           # steps between stop-criterion and failure checks
  max_overlap_fraction: 0.5     # numerical failure if an overlap exceeds this x sigma_S(t)
relax:
  method: hybrid                # hybrid (damped phase + FIRE; docs/accuracy.md) | damped (the report's) | fire
  ke_threshold: 1.0e-10         # damped: stop when K_p is below this, m_u l_u^2 / t_u^2
  ke_measure: network           # K_p over particles in contact (free rattlers ignored) | all
  ke_relative: 0.0              # damped: also stop when K_p < this * U_p (per particle); 0: off
  max_time: 500.0               # cap on damped relaxation, t_u; hitting it is the stop reason
  damped_time: 16.0             # hybrid: length of the damped phase before FIRE, t_u
  force_tolerance: 1.0e-10      # fire/hybrid: stop when max|F_i| < this x mean contact force
  fire_dt_max: 2.0              # FIRE's largest step, in units of h (<= 4; 5 h was unstable)
  fire_max_steps: 2000000       # cap on FIRE iterations
  finish: fire                  # fire/hybrid: fire: FIRE's balance; newton: then Newton to
                                # finish_tolerance and a stability check (docs/protocol.md)
  finish_tolerance: 1.0e-12     # newton: max|F_i| / mean contact force
  max_escapes: 5                # newton: saddles stepped off before the run is failed
  early_stop_unjammed: true     # stop unjammed runs early (docs/protocol.md)
  unjammed_min_time: 16.0       # damped: earliest energy-ratio verdict, t_u after growth
  unjammed_ratio: 1.0           # damped: unjammed if U_p <= ratio x K_p ...
  unjammed_ke: 1.0e-7           # ... while K_p <= this (far below a jammed packing's U_p) ...
  unjammed_window: 5.0          # ... for this long, t_u (docs/protocol.md)
  unjammed_energy: 1.0e-16      # unjammed if U_p / k_n is below this (RMS overlap ~ 1e-8)
record:
  series_interval: 0.5          # time-series sampling interval, t_u (not part of the run id)
  snapshot_interval: 0.0        # full snapshots (positions, velocities) every this many t_u; 0 = none
observables:                    # computed into /observables of every complete run (not in the run id)
  enabled: true
  gxi_xi_max: 2.5               # g(xi) up to this xi = r_ij / (r_i + r_j)
  gxi_fine_range: 0.05          # fine bins in [1 - this, 1] to resolve the peak just below contact
  gxi_fine_width: 2.0e-4        # their width (recorded with the result: /observables/gxi/edges)
  gxi_coarse_width: 0.01        # the other bins' width
quasistatic:                    # protocol: quasistatic (docs/protocol.md)
  start: growth                 # start packing: one growth run | bisection (to the growth protocol's phi_c)
  start_phi: 0.86               # growth: one growth run at this phi (at start_hi if not jammed)
  start_relax: fire             # growth: its end minimised by FIRE at once; relax: as relax: says (2x)
  start_lo: 0.80                # start packing: shared-path bisection between this (unjammed) ...
  start_hi: 0.90                # ... and this (jammed); its jammed end is decompressed
  start_resolution: 1.0e-3      # ... to this bracket
  resolution: 1.0e-7            # bracket of phi_J by affine steps + FIRE minimisation
  first_step: 1.0e-3            # first decompression step (doubles until unjammed)
  decide_tolerance: 1.0e-3      # a trial is jammed once max|F_i| < this * mean contact force,
  plateau: 1.0e-4               # ... or its energy changes by < this per 1000 FIRE steps
  decide_max_steps: 200000      # FIRE steps per trial (then: jammed if the energy is above the floor)
  fire_dt_max: 0.1              # FIRE's largest step in trials and states, in t_c(S-S) (< 0.26: stable)
  marginal: 2.0                 # balanced within this many resolutions of p = 0: not jammed
  force_tolerance: 1.0e-6       # each state: max|F_i| / mean contact force
  max_steps: 2000000            # FIRE steps per state
  finish: newton                # states and phi_J trials: newton: FIRE's balance, then Newton to
                                # finish_tolerance and a stability check, saddles stepped off
                                # (docs/protocol.md); fire: FIRE's balance alone
  finish_tolerance: 1.0e-12     # newton: max|F_i| / mean contact force
  max_escapes: 5                # newton: saddles stepped off before the state is failed
