# What `dvc repro` runs (dvc.yaml reads this file as its variables).
# profile: full = the paper's settings; quick = a first run in minutes (pipeline/profiles/).
profile: full
# The cities built and the training city are eval.cities and sac.train_city of
# pipeline/params.yaml (dvc.yaml reads them there; the quick profile evaluates two of them).
methods: [sparsepilot, sparsepilot-random, raw-sac, sparsepilot-tuned]
studies: [cross-city, motivation, horizon, budget, robustness, fidelity]
tables: [probing, fairness]         # studies read from the cross-city episodes
# The belief-value study's configurations (pipeline/profiles/belief-value-<name>.yaml;
# default: none over the profile), each trained for two seeds of sac.seeds.
belief_value: [default, one-hotspot, uniform, two-hotspots, paper-1m, scattered-start]
# The experiments (pipeline/profiles/experiment-<name>.yaml; default: none over the
# profile), each trained for every seed of its experiment.seeds and evaluated in its cities.
experiments: [default, layout-one, layout-pool, layout-eval, reward-shares, reward-no-load, reward-coverage, steps-60k, action-gain, action-target, low-entropy, warm-start, target-no-load, warm-target, warm-target-alpha, residual, residual-cnn, residual-coverage, residual-horizontal, residual-one-hotspot, planner, planner-one-hotspot]
# Where scenes come from: osm (download with osmnx, online), local (OSM files: add
# "--osm-dir DIR" to args) or scene (existing Sionna scenes: "--scene-dir DIR"). The
# committed dvc.lock came from the shared Sionna scenes, offline; a user without them sets
# source: osm and args: "".
scenes:
  source: scene
  args: "--scene-dir ../shared/scenes"
