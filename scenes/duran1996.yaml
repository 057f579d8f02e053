# The simulation of Luding, Duran, Clement and Rajchenbach, "Discontinuous decompaction of a
# falling sandpile", Phys. Rev. E (1996): section II B 3 and the caption of Fig. 3(b).
# Schema: include/fallens/scene_yaml.hpp. Plain keys are SI; keys ending in _d are in units of
# the particle diameter d.
name: duran1996

particles:
  diameter: 1.5e-3    # d = 1.5 mm, the oxidized aluminium beads (II A)
  density: 2700       # aluminium, kg/m^3; it only sets the unit of mass
  count: 1562         # N = 1562, "so that the array consists of about 80 layers" (II B 3)

width_d: 20.2         # L = 20.2 d (II B 3, Fig. 3b); with 80 layers S0 = h0/L ~ 3.5
gravity: 9.81

contacts:             # Fig. 3(b)
  eps: 0.99           # particle-particle normal restitution
  mu: 0.5             # particle-particle Coulomb friction
  beta0: 0.2          # maximum tangential restitution, beta_0
  eps_w: 0.98         # particle-wall: eps_w, mu_w, beta_0w (both walls, uniform)
  mu_w: 1.0
  beta0w: 0.2

protocol:
  lattice_spacing_d: 1.01  # triangular lattice constant s = 1.01 d (II B 3)
  v0: 0.06            # m/s, velocities uniform in [-v0, v0] (an rms of 0.049 m/s at -t_r)
  t_relax: 0.05       # s, relaxation on the piston from -t_r to 0 with eps = eps_w = 1 and
                      # mu = mu_w = 0 (II B 3)
  t_end: 0.1          # s: the snapshots of Fig. 3 reach t = 0.08 s
  remove_piston: true # "at time t = 0 we remove the bottom"
  v_rms_at_removal: 0.05  # m/s: "v(t = 0) ~ 0.05 m/s" (Fig. 3b). The elastic relaxation alone
                      # leaves 0.082 m/s: the lattice settles under gravity and heats itself, so
                      # all velocities are rescaled by one factor at t = 0
  seed: 1

stability:
  t_c: 1e-9           # s, TC model against inelastic collapse (Luding and McNamara 1998); the
                      # t_c study (README, fallens-tc-study) finds Gamma_0 biased by +0.06 at
                      # 1e-6 s and by +0.005 +- 0.009 (within the error of TC off) at 1e-9 s

measure:
  packing:            # Fig. 4: packing fraction against height at the Fig. 3 snapshot times
    times: [0, 0.02, 0.04, 0.06, 0.08]
    bin_height_d: 2
  pressure:           # Fig. 5: wall pressure over Delta t = 0.01 s on segments ~6 layers high
    segment_layers: 6
    window: 0.01
    profile_times: [0.02, 0.04, 0.06, 0.08]
    series_dt: 1e-4   # the time series the pressure spectra are made from
  top: {dt: 5e-4}     # Fig. 6: h_top(t); Gamma (Eq. 7) is fitted to the centre of mass, h_cm(t)
  # III: blocks are clusters of particles bonded when their gap is below bond_gap_d
  # (0.05 d: the loosened bands of the falling pile open to a few hundredths of d)
  cracks: {dt: 1e-3, bin_height_d: 1, bond_gap_d: 0.05, min_gap_d: 1}
  energy: {dt: 1e-3}
  snapshots:          # Fig. 3(b): snapshots at 0.02 s intervals after the piston is removed
    times: [0, 0.02, 0.04, 0.06, 0.08]
