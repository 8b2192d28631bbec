# Belief-value study (issue 15): nine users in ten in two tight hotspots placed at random.
# Over pipeline/params.yaml.
episode:
  hotspot_share: 0.9
  n_hotspots: 2
  hotspot_std_m: 60.0
