# laser_noise: range += N(0, sigma_fraction x range) while triggered.
sigma_fraction: 0.3
noise_period: 15.0   # s of noise per trigger
seed: -1             # -1: a different noise each run
