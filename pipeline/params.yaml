# SparsePilot: every parameter of the pipeline, one section per stage.
# Numbers from the paper are marked "paper"; the rest are our own
# documented choices ("ours"). Loaded once into frozen dataclasses by sparsepilot.config.

scene:
  region_half_size_m: 1000.0        # paper: service region x, y in [-1000, 1000] m, local ENU
  fetch_margin_m: 150.0             # ours: extra radius fetched so that edge buildings are whole
  overpass_date: null               # ours: ISO date to pin Overpass queries ("2025-05-28T00:00:00Z"), null = today
  level_height_m: 3.0               # paper/ours: building:levels x 3 m
  min_footprint_area_m2: 4.0        # ours: smaller footprints are slivers and dropped
  min_footprint_width_m: 1.0        # ours: thinner footprints are slivers and dropped
  min_building_height_m: 2.0        # ours: flatter parts (patches, kerbs) are not buildings
  max_building_height_m: 600.0      # ours: above this a height tag or mesh is absurd (tallest US building: 541 m)
  min_osm_coverage: 0.1             # ours: share of the region an OSM file must cover, else an error
  building_material: itu_concrete   # ours: ITU-R P.2040 concrete for every building
  ground_material: itu_medium_dry_ground  # ours: ITU-R P.2040 medium-dry ground
  building_thickness_m: 0.2         # ours: slab thickness of walls and roofs (refraction)
  ground_thickness_m: 1.0           # ours: thick enough that the ground acts as a half-space
  bs_mast_height_m: 5.0             # ours: base-station antenna height above the roof it stands on
  bs_ground_mast_height_m: 25.0     # ours: antenna height where a BS site has no building
  surfaces: original                # ours: an imported scene's radio surfaces are its XML's (Sionna RT's), not our extrusion ...
  original_max_ground_m: 1.0        # ours: ... where it stands on flat ground: 90 % of its buildings at most this [m] above z = 0

radio:
  carrier_frequency_hz: 3.5e9       # paper
  tx_power_dbm: 44.0                # paper: BS and UAV alike
  antenna_pattern: tr38901          # paper: 3GPP TR 38.901 element, vertical polarisation
  polarization: V                   # paper
  cell_size_m: 5.0                  # paper: 5 m x 5 m radio-map cells
  rx_height_m: 1.5                  # paper: ground-user height
  rss_clip_dbm: [-140.0, -20.0]     # paper
  max_depth: 2                      # paper
  samples_per_tx: 100000            # paper (Sionna RT)
  los: true                         # paper
  specular_reflection: true         # paper
  refraction: true                  # paper
  fidelity: paper                   # ours: paper (Sionna's Monte-Carlo estimator) | converged
  converged_subsamples: 2           # ours: converged cells average 2 x 2 points (Sionna's maps are cell means)
  uav_lattice_xy_m: 50.0            # ours: UAV maps are computed at positions quantised to this
  uav_lattice_z_m: 20.0             # ours: ... and this (see benchmarks/bench_radiomap.py)

coverage:
  threshold_dbm: -90.0              # paper: tau
  target_rss_dbm: -80.0             # paper: r_tar

episode:
  n_users: 150                      # paper
  n_uavs: 5                         # paper
  horizon: 5                        # paper: T
  max_dxy_m: 250.0                  # paper
  max_dz_m: 40.0                    # paper
  uav_z_range_m: [50.0, 220.0]      # paper
  safety_margin_m: 1.0              # paper: invalid below roof + 1 m
  hotspot_share: 0.6                # ours: share of users in hotspots, the rest uniform
  n_hotspots: 3                     # ours
  hotspot_std_m: 120.0              # ours
  hotspot_extent_m: 700.0           # ours: hotspot centres within |x|, |y| <= this
  initial_depot_radius_m: 800.0     # ours: the UAVs start clustered around a depot this far out
  initial_spread_m: 100.0           # ours: ... within this radius of it
  initial_z_m: [50.0, 70.0]         # ours: ... low (a degraded network; see README)
  layout_seeds: null                # ours: null = fresh users and start every episode; [s, ...] = one of these seeds' layouts

probing:
  grid_size: 10                     # paper: N_g
  cells_per_step: 3                 # paper: K_c
  users_per_cell: 2                 # paper: K_u
  ucb_beta: 1.0                     # paper
  alpha: 0.7                        # paper: outage vs deficiency weight
  deficiency_max_db: 60.0           # paper: D_max
  epsilon: 0.1                      # ours: epsilon-greedy probing at test time

belief:
  init: [0.5, 0.0, 1.0]             # paper: outage, deficiency, uncertainty
  eta: 1.0                          # paper: replacement update

reward:
  percentile: 10                    # paper: k
  w_coverage_gain: 20.0             # paper: w_c
  w_percentile_gain: 0.20           # paper: w_p
  w_mean_gain: 0.05                 # paper: w_mu
  w_coverage: 2.0                   # paper: w_C
  w_percentile: 0.03                # paper: w_P
  w_load: 0.02                      # paper: w_L
  w_movement: 0.01                  # paper: w_M
  w_invalid: 30.0                   # paper: w_I
  load_users: all                   # ours: l_j counts every user associated with its max-RSS transmitter (all) or only those it covers (covered); README
  load_unit: users                  # ours: l_j a count of users (users) or a share of the N_u users (share); the paper gives no unit

sac:
  total_steps: 20000                # paper
  net_arch: [256, 256]              # paper
  learning_rate: 3.0e-4             # paper
  batch_size: 256                   # paper
  buffer_size: 1000000              # paper
  gamma: 0.95                       # paper
  tau: 0.005                        # paper
  ent_coef: auto                    # paper
  target_entropy: auto              # ours (the paper gives none): SB3's default, -dim(A) = -15
  action: displacement              # ours: displacement = a step within the limits (the paper's); target = a position in the region; residual = an offset from the fixed deployment; both flown towards at up to the limits
  action_gain: 1.0                  # ours: 1 = the policy's action as it is (the paper's); > 1 lets a squashed Gaussian reach the limits
  features: flat                    # ours: flat = an MLP on the whole observation (the paper's); cnn = the belief map through a small CNN first
  residual_reach_m: [250.0, 250.0, 80.0]  # ours: [m] (x, y, z) a residual action of 1 moves the target this far from the fixed deployment (one step across, two up)
  warm_start: none                  # ours: none (the paper's) or fixed = behaviour cloning from the best fixed deployment, then SAC
  warm_start_episodes: 200          # ours: [episodes] the fixed deployment is flown for the cloning's demonstrations
  warm_start_steps: 2000            # ours: [gradient steps] of the actor's cloning
  train_city: raleigh               # paper
  seeds: [0, 1, 2]                  # ours: one model per seed; tables give the 95 % interval across them
  checkpoint_every: 2000            # ours: steps between training checkpoints (taken at an episode's end); a rerun resumes from the last

tuned:                              # the sparsepilot-tuned method: SparsePilot with these SAC settings in place of sac's (ours; docs/experiments.md, experiment residual)
  action: residual                  # ours: an offset from the city's best fixed deployment (sac.residual_reach_m)
  warm_start: fixed                 # ours: behaviour cloning from the best fixed deployment first
  ent_coef: auto_0.01               # ours: SB3's auto-tuned coefficient, starting at 0.01 instead of 1
  residual_reach_m: [250.0, 250.0, 80.0]  # ours: [m] (x, y, z) how far the residual moves a target from the fixed deployment

eval:
  episodes: 20                      # paper
  seed: 1000                        # ours: episode e uses seed + e
  cities: [raleigh, atlanta, boston, chicago, los_angeles, san_francisco, seattle]  # paper

studies:                            # the paper's evaluation studies (its Sec. V); each one's points (ours unless noted)
  horizons: [1, 2, 3, 4, 5]         # paper: T = 1..5, averaged over cities and in Raleigh, Boston
  budgets: [[1, 1], [1, 2], [2, 2], [3, 2], [2, 4], [4, 3], [4, 4], [6, 4]]  # [K_c, K_u] pairs
  budget_city: raleigh              # paper
  rss_noise_db: [0.0, 1.0, 2.0, 4.0, 6.0]      # paper: 0..6 dB
  delay_steps: [0, 1, 2]                       # paper: 0..2 steps
  localisation_error: [0.0, 0.1, 0.2, 0.3]     # paper: 0..30 % in a neighbouring cell
  robustness_city: raleigh          # paper
  motivation_cities: [raleigh, atlanta, boston]  # paper
  fidelity_samples: [100000, 1000000, 10000000]  # the twin-fidelity study: paper-mode samples, plus converged mode
  fidelity_cities: [raleigh]        # ours: 10M-sample maps cost ~1 s each

theory:                             # the theory study: the paper's Lemma 1, Lemma 2 and Theorem 1 on rollouts
  delta: 0.05                       # ours: the bounds' confidence parameter delta (the paper names none)

perfect_information:                # the perfect-information study: best blind deployments and oracles (ours)
  train_episodes: 100               # ours: episodes the fixed deployments are optimised on
  train_seed: 5000                  # ours: ... with seeds from this (apart from the evaluation's)
  lattice_xy_m: null                # ours: candidates' horizontal spacing [m]; null = radio.uav_lattice_xy_m
  lattice_z_m: null                 # ours: candidates' vertical spacing [m]; null = radio.uav_lattice_z_m
  exact: false                      # ours: also solve both oracles exactly (integer programs, HiGHS)
  time_limit_s: 120.0               # ours: per episode and exact oracle [s]

planning:                           # the non-learned planners (sparsepilot/planning; ours)
  ring_radii_m: [300.0, 400.0, 500.0, 600.0, 700.0, 800.0]  # ours: the blind ring's radii tried on training episodes
  ring_z_m: [100.0, 140.0, 180.0, 220.0]  # ours: ... and its altitudes (inside episode.uav_z_range_m)
  ring_fit_episodes: 20             # ours: the first this many of perfect_information's training episodes fit the ring
  support_m: 50.0                   # ours: [m] the belief planner counts expected users at outdoor points this far apart
  particles: 4000                   # ours: particles of the planner's posterior over the hotspot centres

belief_value:                       # the belief-value study, per configuration (pipeline/profiles/belief-value-*.yaml)
  train_seeds: 2                    # ours: each configuration trains and evaluates the first 2 of sac.seeds

experiment:                         # an experiment (pipeline/profiles/experiment-<name>.yaml): what it trains and evaluates (ours)
  seeds: [0, 1, 2, 3, 4]            # ours: the training seeds of each model it trains
  trained: [sparsepilot]            # ours: the methods it trains in sac.train_city
  methods: [static, fixed, ring, sparsepilot]  # ours: the methods it evaluates (trained, baselines or planners)
  cities: null                      # ours: where it evaluates; null = eval.cities
  versus: null                      # ours: the experiment it changes one thing of, paired with it in experiments-summary; null = default only

twin_parity:                        # the twin-parity study: our UAV maps against Sionna RT on the original scene XML (ours)
  cities: [raleigh, boston]         # ours: the cities whose scenes are imported from the shared Sionna XML
  positions_per_city: 20            # ours: UAV transmitters drawn per city
  seed: 0                           # ours: the positions' random seed (with the city's name)
  z_range_m: [50.0, 220.0]          # ours: [m] altitudes drawn in (the paper's UAV range, episode.uav_z_range_m)
  roof_clearance_m: 1.0             # ours: [m] a position over a footprint is at least this above its roof
  paper_samples: [100000, 1000000]  # ours: [rays] paper-mode samples per transmitter, ours and Sionna's at each
  paper_seeds: 10                   # ours: Sionna's maps per paper sample count (their mean and std)
  reference_samples: 100000000      # ours: [rays] per Sionna map of the converged-mode reference (every seed shoots the same directions: more rays, not more seeds, fill a far cell)
  reference_seeds: 2                # ours: the converged-mode reference is the mean of this many Sionna maps
  coverage_target_pp: 3.0           # ours: [pp] converged coverage should lie within this of the reference's
  reach_target_pp: 0.2              # ours: [pp] paper-mode reach should lie within this of Sionna's seed mean
  agreement_margin_pp: 2.0          # ours: [pp] converged decision agreement should be at least Sionna's self-agreement minus this

executor:                           # ours: how stages run their tasks; changes no result
  kind: processes                   # serial, processes (local) or ray (a cluster)
  jobs: 2                           # local worker processes (or CPUs of a local Ray cluster)
  address: ""                       # Ray: "" = $RAY_ADDRESS, else a local cluster
  max_retries: 2                    # reruns of a task whose worker died
