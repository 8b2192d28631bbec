# The paper's reported numbers (its Sec. V), the reference REPRODUCTION.md sets ours
# beside. These are the authors' results, not inputs of any stage.
cross_city_coverage_pct:            # cross-city average final coverage
  sparsepilot: 63.08
  sparsepilot-random: 58.30
  raw-sac: 53.59
  greedy: 32.23
static_coverage_pct: 25.15          # not stated: 63.08 % less the 37.93 pp gain (Sec. V-B)
coverage_gain_pp: 37.93             # SparsePilot over the initial deployment
measurements_per_episode: 23.21     # SparsePilot
full_observation_share_pct: 3.1     # "about 3.1 % of the full-observation budget" (Sec. V-B)
horizon:                            # T: [coverage %, measurements]
  1: [32.81, 4.65]
  5: [63.08, 23.21]
budget:
  best_coverage_pct: 89.60          # Raleigh, at about 23.5 probes per episode
  probes_at_best: 23.5
  diminishing_after_users: 16
robustness:                         # Raleigh
  clean_coverage_pct: 89.60
  noise_6db_coverage_pct: 89.50
  delay_2_coverage_pct: 86.23
  delay_2_rss_drop_db: 3.90
  noise_largest_drop_pp: 0.23       # at 4 dB noise
  localisation_30_range_pct: [89.50, 89.93]  # coverage with up to 30 % localisation errors
probing_table_std:                  # Table II's std across the city averages: coverage pp, mean RSS dB
  sparsepilot-random: [12.61, 11.79]
  sparsepilot-epsilon: [13.51, 12.89]
  sparsepilot: [12.49, 12.03]
ucb_gain_pp:                        # Sec. V-E: UCB's coverage gain over the other probing rules
  over_random: 4.77
  over_epsilon: 1.59
probing_table:                      # coverage %, mean RSS dBm
  sparsepilot-random: [58.30, -88.33]
  sparsepilot-epsilon: [61.49, -85.29]
  sparsepilot: [63.08, -83.84]
table_1:                            # Table I, the RF and ray-tracing configuration: [parameter, the paper's value, the parameters that set ours]
  - [maximum ray depth, "2", [radio.max_depth]]
  - [ray-tracing samples, "100,000 per transmitter", [radio.samples_per_tx]]
  - [radio-map cell size, "5 m x 5 m", [radio.cell_size_m]]
  - [ground-user height, "1.5 m", [radio.rx_height_m]]
  - [carrier frequency, "3.5 GHz", [radio.carrier_frequency_hz]]
  - [antenna model, "TR 38.901, vertical polarization", [radio.antenna_pattern, radio.polarization]]
  - [BS and UAV transmit power, "44 dBm", [radio.tx_power_dbm]]
  - [coverage threshold tau, "-90 dBm", [coverage.threshold_dbm]]
  - [target RSS r_tar, "-80 dBm", [coverage.target_rss_dbm]]
  - [propagation effects, "LoS, reflection, refraction", [radio.los, radio.specular_reflection, radio.refraction]]
  - [RSS clipping range, "[-140, -20] dBm", [radio.rss_clip_dbm]]
  - [coverage metric, "strongest RSS over UAVs and BSs", []]
