# campaigns/laptop.yaml under `protocol: shared-growth`: each of the 20 samples grows once, to
# phi = 0.900 (the grid's highest), and the 31 target phi branch off that path as it crosses
# them (docs/protocol.md). Same runs otherwise; README "Shared growth" compares the two.
name: laptop-shared
output: results/laptop-shared
protocol: shared-growth
system: {n_particles: 1024}
grid:
  rho: [1.2, 1.4, 1.8, 2.4]
  phi: [0.800, 0.810, 0.820, 0.825, 0.830,
        0.8350, 0.8365, 0.8380, 0.8395, 0.8410, 0.8425, 0.8440, 0.8455, 0.8470, 0.8485, 0.8500,
        0.8515, 0.8530, 0.8545, 0.8560, 0.8575, 0.8590, 0.8605, 0.8620, 0.8635, 0.8650,
        0.870, 0.875, 0.880, 0.890, 0.900]
  seeds: [1, 2, 3, 4, 5]
relax:
  method: hybrid
