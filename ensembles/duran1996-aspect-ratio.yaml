# Reduced acceleration against aspect ratio (Luding et al., PRE 1996, III, Eq. 7 and Fig. 6):
# the continuum model predicts Gamma_0 = exp(-S0 K mu_w) for a pile that stays compact, so
# ln Gamma against S0 gives K mu_w (the experiments give 0.12). Paper scene (Fig. 3b) at the
# paper's width L = 20.2 d; S0 = 3.5 is the paper's pile.
name: duran1996-aspect-ratio
scene_file: ../scenes/duran1996.yaml
aspect_ratio:
  values: [1, 2, 3.5, 5]
  at: fixed_width         # layers = round(S0 L / row height), row height = s sqrt(3)/2
seeds: {count: 16, base: 1000}
target_standard_error: {quantity: gamma, value: 0.005}  # 8 seeds each, then as many as those 8 say, up to 16
output: duran1996-aspect-ratio.h5
