# A first run in minutes: short training, few episodes, coarse sweeps, cheaper radio maps
# (30k samples, a 200 m x 40 m UAV lattice). Numbers from this profile show that the pipeline
# works end to end, not what the paper reports. Under `dvc repro` the scenes and maps of
# every city of params.yaml's eval.cities are still built (dvc.yaml reads the list there);
# this profile evaluates two of them.
# Every section is listed (empty where params.yaml's values hold): DVC reads each stage's
# sections from the profile (see full.yaml).
scene: {}
coverage: {}
episode: {}
probing: {}
belief: {}
reward: {}
radio:
  samples_per_tx: 30000
  uav_lattice_xy_m: 200.0
  uav_lattice_z_m: 40.0
sac:
  total_steps: 1000
  seeds: [0]
  warm_start_episodes: 20       # sparsepilot-tuned's warm start: a short one
  warm_start_steps: 200
tuned: {}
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
  fidelity_samples: [30000, 100000]
theory: {}
perfect_information: {}
planning:
  ring_radii_m: [400.0, 600.0]
  ring_z_m: [140.0, 220.0]
  ring_fit_episodes: 3
belief_value: {}
experiment:
  seeds: [0]
twin_parity:
  positions_per_city: 2
  paper_samples: [20000]
  paper_seeds: 2
  reference_samples: 20000
  reference_seeds: 2
