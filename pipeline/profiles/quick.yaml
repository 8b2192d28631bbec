# A first run in minutes: short training, few episodes, coarse sweeps. Numbers from this
# profile show that the pipeline works, not what the paper reports.
sac:
  total_steps: 1500
eval:
  episodes: 3
  cities: [raleigh, boston]     # Raleigh (trained in) and one unseen city
studies:
  horizons: [1, 3, 5]
  budgets: [[1, 1], [3, 2], [6, 4]]
  rss_noise_db: [0.0, 6.0]
  delay_steps: [0, 2]
  localisation_error: [0.0, 0.3]
  motivation_cities: [raleigh, boston]
  fidelity_samples: [100000, 1000000]
