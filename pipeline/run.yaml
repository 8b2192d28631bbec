# What `dvc repro` runs (dvc.yaml reads this file as its variables).
# profile: full = the paper's settings; quick = a first run in minutes (pipeline/profiles/).
profile: full
# The cities whose scenes and radio maps are built (the evaluated ones are eval.cities of
# the profile's parameters; the quick profile evaluates Raleigh and Boston).
cities: [raleigh, atlanta, boston, chicago, los_angeles, san_francisco, seattle]
train_city: raleigh                 # = sac.train_city
methods: [sparsepilot, sparsepilot-random, raw-sac]
studies: [cross-city, motivation, horizon, budget, robustness, fidelity]
tables: [probing, fairness]         # studies read from the cross-city episodes
# The belief-value study's configurations (pipeline/profiles/belief-value-<name>.yaml;
# default: none over the profile), each trained for two seeds of sac.seeds.
belief_value: [default, one-hotspot]
# Where scenes come from: osm (download with osmnx, online), local (OSM files: add
# "--osm-dir DIR" to args) or scene (existing Sionna scenes: "--scene-dir DIR").
scenes:
  source: osm
  args: ""
