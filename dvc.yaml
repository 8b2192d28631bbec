# `dvc repro` regenerates every table and figure of the paper from the shared Sionna scenes
# (or OSM data, or local OSM files: pipeline/run.yaml). Every stage is one `sparsepilot`
# command; it lists the parameter sections it reads, from params.yaml and
# from the profile (which names every section), and exactly the package code its command
# imports (tests/test_dvc_deps.py), so that a change reruns what depends on it and no more.
vars:
  - pipeline/run.yaml
  # The city list and the training city have one source, the parameters: the cities
  # built are eval.cities of params.yaml (a profile may evaluate fewer of them).
  - pipeline/params.yaml:sac,eval,radio

stages:
  fetch:
    foreach: ${eval.cities}
    do:
      cmd: sparsepilot scenes fetch --city ${item} --source ${scenes.source} ${scenes.args}
        --profile ${profile}
      deps:
        - pipeline/cities.yaml
        - sparsepilot/scene
        - sparsepilot/propagation/__init__.py
        - sparsepilot/propagation/grid.py
        - sparsepilot/cli/scenes.py
        - sparsepilot/cli/common.py
        - sparsepilot/artifacts.py
        - sparsepilot/cities.py
        - sparsepilot/config
        - sparsepilot/frame.py
        - sparsepilot/itu.py
      params:
        - pipeline/params.yaml:
            - scene.region_half_size_m
            - scene.fetch_margin_m
            - scene.overpass_date
            - scene.min_osm_coverage
        - pipeline/profiles/${profile}.yaml:
            - scene
      outs:
        - artifacts/osm/${item}

  scene:
    foreach: ${eval.cities}
    do:
      cmd: sparsepilot scenes build --city ${item} --profile ${profile}
      deps:
        - artifacts/osm/${item}
        - pipeline/cities.yaml
        - sparsepilot/scene
        - sparsepilot/propagation/__init__.py
        - sparsepilot/propagation/grid.py
        - sparsepilot/cli/scenes.py
        - sparsepilot/cli/common.py
        - sparsepilot/artifacts.py
        - sparsepilot/cities.py
        - sparsepilot/config
        - sparsepilot/frame.py
        - sparsepilot/itu.py
      params:
        - pipeline/params.yaml:
            - scene
        - pipeline/profiles/${profile}.yaml:
            - scene
      outs:
        - artifacts/scenes/${item}

  radiomap:
    foreach: ${eval.cities}
    do:
      cmd: sparsepilot radiomap build --city ${item} --profile ${profile}
      deps:
        - artifacts/scenes/${item}
        - sparsepilot/propagation
        - sparsepilot/scene
        - sparsepilot/cli/radiomap.py
        - sparsepilot/cli/common.py
        - sparsepilot/artifacts.py
        - sparsepilot/cities.py
        - sparsepilot/config
        - sparsepilot/frame.py
        - sparsepilot/itu.py
      params:
        - pipeline/params.yaml:
            - radio
            - coverage
        - pipeline/profiles/${profile}.yaml:
            - radio
            - coverage
      outs:
        - artifacts/radiomaps/${item}

  uav-lattice:                      # every UAV map of the city's lattice, ahead of the trainings
    foreach: ${eval.cities}
    do:
      cmd: sparsepilot radiomap lattice --city ${item} --profile ${profile}
      deps:
        - artifacts/scenes/${item}
        - sparsepilot/propagation
        - sparsepilot/scene
        - sparsepilot/cli/radiomap.py
        - sparsepilot/cli/common.py
        - sparsepilot/artifacts.py
        - sparsepilot/cities.py
        - sparsepilot/config
        - sparsepilot/frame.py
        - sparsepilot/itu.py
      params:
        - pipeline/params.yaml:
            - radio
            - episode
        - pipeline/profiles/${profile}.yaml:
            - radio
            - episode
      outs:
        # the record of the full lattice (radio.fidelity of params.yaml, as the city list
        # is eval.cities of params.yaml); the maps themselves are the UAV-map memo
        - artifacts/uav-maps/${item}/lattice-${radio.fidelity}.json

  train:                            # every seed of sac.seeds (the profile's), one model each
    foreach: ${methods}
    do:
      cmd: sparsepilot train --method ${item} --city ${sac.train_city} --profile ${profile}
      deps:
        - artifacts/scenes/${sac.train_city}
        - artifacts/radiomaps/${sac.train_city}
        - artifacts/uav-maps/${sac.train_city}/lattice-${radio.fidelity}.json
        - sparsepilot/agents
        - sparsepilot/evaluation/__init__.py
        - sparsepilot/evaluation/oracle.py
        - sparsepilot/env
        - sparsepilot/planning
        - sparsepilot/probing
        - sparsepilot/propagation
        - sparsepilot/scene
        - sparsepilot/methods.py
        - sparsepilot/cli/train.py
        - sparsepilot/cli/common.py
        - sparsepilot/artifacts.py
        - sparsepilot/cities.py
        - sparsepilot/config
        - sparsepilot/frame.py
        - sparsepilot/itu.py
        - sparsepilot/studies/belief_configs.py
        - sparsepilot/studies/belief_training.py
        - sparsepilot/studies/experiment_configs.py
        - sparsepilot/studies/experiment_training.py
        - sparsepilot/studies/profile_training.py
        - sparsepilot/studies/placements.py
        - sparsepilot/studies/profiles.py
        - sparsepilot/studies/result.py
      params:
        - pipeline/params.yaml:
            - sac
            - episode
            - probing
            - belief
            - reward
            - radio
            - coverage
            - perfect_information
            - tuned
        - pipeline/profiles/${profile}.yaml:
            - sac
            - episode
            - probing
            - belief
            - reward
            - radio
            - coverage
            - perfect_information
            - tuned
      outs:
        - artifacts/models/${item}

  eval:
    foreach: ${studies}
    do:
      cmd: sparsepilot eval --study ${item} --profile ${profile}
      deps:
        - artifacts/scenes
        - artifacts/radiomaps
        - artifacts/models
        - sparsepilot/evaluation
        - sparsepilot/agents
        - sparsepilot/env
        - sparsepilot/probing
        - sparsepilot/propagation
        - sparsepilot/scene
        - sparsepilot/logs
        - sparsepilot/methods.py
        - sparsepilot/records.py
        - sparsepilot/cli/evaluate.py
        - sparsepilot/cli/common.py
        - sparsepilot/artifacts.py
        - sparsepilot/cities.py
        - sparsepilot/config
        - sparsepilot/frame.py
        - sparsepilot/itu.py
        - sparsepilot/studies/belief_configs.py
        - sparsepilot/studies/evaluation.py
        - sparsepilot/studies/experiment_configs.py
        - sparsepilot/studies/profiles.py
        - sparsepilot/studies/registry.py
        - sparsepilot/studies/result.py
        - sparsepilot/studies/placements.py
        - sparsepilot/planning
      params:
        - pipeline/params.yaml:
            - episode
            - probing
            - belief
            - reward
            - radio
            - coverage
            - eval
            - studies
            - sac.seeds
        - pipeline/profiles/${profile}.yaml:
            - episode
            - probing
            - belief
            - reward
            - radio
            - coverage
            - eval
            - studies
            - sac
      outs:
        - artifacts/eval/${item}
        - artifacts/logs/${item}:
            cache: false

  table:
    foreach: ${tables}
    do:
      cmd: sparsepilot eval --study ${item} --profile ${profile}
      deps:
        - artifacts/eval/cross-city/episodes.parquet
        - sparsepilot/evaluation
        - sparsepilot/agents
        - sparsepilot/env
        - sparsepilot/probing
        - sparsepilot/propagation
        - sparsepilot/scene
        - sparsepilot/logs
        - sparsepilot/methods.py
        - sparsepilot/records.py
        - sparsepilot/cli/evaluate.py
        - sparsepilot/cli/common.py
        - sparsepilot/artifacts.py
        - sparsepilot/cities.py
        - sparsepilot/config
        - sparsepilot/frame.py
        - sparsepilot/itu.py
        - sparsepilot/studies/belief_configs.py
        - sparsepilot/studies/evaluation.py
        - sparsepilot/studies/experiment_configs.py
        - sparsepilot/studies/profiles.py
        - sparsepilot/studies/registry.py
        - sparsepilot/studies/result.py
        - sparsepilot/studies/placements.py
        - sparsepilot/planning
      params:
        - pipeline/params.yaml:
            - eval
        - pipeline/profiles/${profile}.yaml:
            - eval
      outs:
        - artifacts/eval/${item}

  theory:                           # the paper's Lemma 1, Lemma 2 and Theorem 1 on rollouts
    cmd: sparsepilot eval --study theory --profile ${profile}
    deps:
      - artifacts/scenes/${sac.train_city}
      - artifacts/radiomaps/${sac.train_city}
      - artifacts/models
      - sparsepilot/env
      - sparsepilot/figures
      - sparsepilot/logs
      - sparsepilot/probing
      - sparsepilot/agents/__init__.py
      - sparsepilot/agents/baselines.py
      - sparsepilot/cli/common.py
      - sparsepilot/cli/evaluate.py
      - sparsepilot/evaluation/__init__.py
      - sparsepilot/evaluation/methods.py
      - sparsepilot/evaluation/metrics.py
      - sparsepilot/evaluation/stats.py
      - sparsepilot/evaluation/studies.py
      - sparsepilot/evaluation/tables.py
      - sparsepilot/evaluation/theory.py
      - sparsepilot/propagation/__init__.py
      - sparsepilot/propagation/antenna.py
      - sparsepilot/propagation/cache.py
      - sparsepilot/propagation/converged.py
      - sparsepilot/propagation/embree_engine.py
      - sparsepilot/propagation/engines.py
      - sparsepilot/propagation/factory.py
      - sparsepilot/propagation/geometry.py
      - sparsepilot/propagation/grid.py
      - sparsepilot/propagation/interaction.py
      - sparsepilot/propagation/kernels.py
      - sparsepilot/propagation/lookup.py
      - sparsepilot/propagation/materials.py
      - sparsepilot/propagation/paper.py
      - sparsepilot/propagation/radiomap.py
      - sparsepilot/propagation/sionna_engine.py
      - sparsepilot/propagation/solver.py
      - sparsepilot/propagation/transmitter.py
      - sparsepilot/propagation/uav.py
      - sparsepilot/scene/__init__.py
      - sparsepilot/scene/build.py
      - sparsepilot/scene/export.py
      - sparsepilot/scene/features.py
      - sparsepilot/scene/footprints.py
      - sparsepilot/scene/heights.py
      - sparsepilot/scene/importer.py
      - sparsepilot/scene/mesh.py
      - sparsepilot/scene/osm.py
      - sparsepilot/scene/preview.py
      - sparsepilot/scene/sites.py
      - sparsepilot/studies/belief_configs.py
      - sparsepilot/studies/experiment_configs.py
      - sparsepilot/studies/profiles.py
      - sparsepilot/studies/registry.py
      - sparsepilot/studies/result.py
      - sparsepilot/studies/theory.py
      - sparsepilot/studies/theory_tables.py
      - sparsepilot/agents/actions.py
      - sparsepilot/artifacts.py
      - sparsepilot/cities.py
      - sparsepilot/config
      - sparsepilot/frame.py
      - sparsepilot/itu.py
      - sparsepilot/methods.py
      - sparsepilot/records.py
      - sparsepilot/evaluation/oracle.py
      - sparsepilot/studies/placements.py
      - sparsepilot/planning
      - sparsepilot/agents/sac.py
      - sparsepilot/agents/features.py
      - sparsepilot/agents/warm_start.py
    params:
      - pipeline/params.yaml:
          - episode
          - probing
          - belief
          - reward
          - radio
          - coverage
          - eval
          - sac.seeds
          - sac.train_city
          - theory
      - pipeline/profiles/${profile}.yaml:
          - episode
          - probing
          - belief
          - reward
          - radio
          - coverage
          - eval
          - sac
          - theory
    outs:
      - artifacts/eval/theory

  perfect-information:              # the best blind deployments and the per-episode oracles
    cmd: sparsepilot eval --study perfect-information --profile ${profile}
    deps:
      - artifacts/scenes
      - artifacts/radiomaps
      - sparsepilot/env
      - sparsepilot/probing
      - sparsepilot/cli/common.py
      - sparsepilot/cli/evaluate.py
      - sparsepilot/evaluation/__init__.py
      - sparsepilot/evaluation/metrics.py
      - sparsepilot/evaluation/oracle.py
      - sparsepilot/evaluation/stats.py
      - sparsepilot/evaluation/studies.py
      - sparsepilot/evaluation/tables.py
      - sparsepilot/propagation/__init__.py
      - sparsepilot/propagation/antenna.py
      - sparsepilot/propagation/cache.py
      - sparsepilot/propagation/converged.py
      - sparsepilot/propagation/embree_engine.py
      - sparsepilot/propagation/engines.py
      - sparsepilot/propagation/factory.py
      - sparsepilot/propagation/geometry.py
      - sparsepilot/propagation/grid.py
      - sparsepilot/propagation/interaction.py
      - sparsepilot/propagation/kernels.py
      - sparsepilot/propagation/lookup.py
      - sparsepilot/propagation/materials.py
      - sparsepilot/propagation/paper.py
      - sparsepilot/propagation/radiomap.py
      - sparsepilot/propagation/sionna_engine.py
      - sparsepilot/propagation/solver.py
      - sparsepilot/propagation/transmitter.py
      - sparsepilot/propagation/uav.py
      - sparsepilot/scene/__init__.py
      - sparsepilot/scene/build.py
      - sparsepilot/scene/export.py
      - sparsepilot/scene/features.py
      - sparsepilot/scene/footprints.py
      - sparsepilot/scene/heights.py
      - sparsepilot/scene/importer.py
      - sparsepilot/scene/mesh.py
      - sparsepilot/scene/osm.py
      - sparsepilot/scene/preview.py
      - sparsepilot/scene/sites.py
      - sparsepilot/studies/belief_configs.py
      - sparsepilot/studies/experiment_configs.py
      - sparsepilot/studies/perfect_information.py
      - sparsepilot/studies/placements.py
      - sparsepilot/studies/profiles.py
      - sparsepilot/studies/registry.py
      - sparsepilot/studies/result.py
      - sparsepilot/artifacts.py
      - sparsepilot/cities.py
      - sparsepilot/config
      - sparsepilot/frame.py
      - sparsepilot/itu.py
      - sparsepilot/methods.py
      - sparsepilot/records.py
    params:
      - pipeline/params.yaml:
          - episode
          - probing
          - belief
          - reward
          - radio
          - coverage
          - eval
          - perfect_information
      - pipeline/profiles/${profile}.yaml:
          - episode
          - probing
          - belief
          - reward
          - radio
          - coverage
          - eval
          - perfect_information
    outs:
      - artifacts/eval/perfect-information

  belief-value-models:              # the belief-value study's trainings, per configuration
    foreach: ${belief_value}
    do:
      cmd: sparsepilot train --belief-config ${item} --profile ${profile}
      deps:
        - artifacts/scenes/${sac.train_city}
        - artifacts/radiomaps/${sac.train_city}
        - artifacts/uav-maps/${sac.train_city}/lattice-${radio.fidelity}.json
        - artifacts/models/sparsepilot
        - pipeline/profiles
        - sparsepilot/evaluation/__init__.py
        - sparsepilot/evaluation/oracle.py
        - sparsepilot/env
        - sparsepilot/planning
        - sparsepilot/probing
        - sparsepilot/agents/__init__.py
        - sparsepilot/agents/sac.py
        - sparsepilot/agents/features.py
        - sparsepilot/agents/train.py
        - sparsepilot/cli/common.py
        - sparsepilot/cli/train.py
        - sparsepilot/propagation/__init__.py
        - sparsepilot/propagation/antenna.py
        - sparsepilot/propagation/cache.py
        - sparsepilot/propagation/converged.py
        - sparsepilot/propagation/embree_engine.py
        - sparsepilot/propagation/engines.py
        - sparsepilot/propagation/factory.py
        - sparsepilot/propagation/geometry.py
        - sparsepilot/propagation/grid.py
        - sparsepilot/propagation/interaction.py
        - sparsepilot/propagation/kernels.py
        - sparsepilot/propagation/lookup.py
        - sparsepilot/propagation/materials.py
        - sparsepilot/propagation/paper.py
        - sparsepilot/propagation/radiomap.py
        - sparsepilot/propagation/sionna_engine.py
        - sparsepilot/propagation/solver.py
        - sparsepilot/propagation/transmitter.py
        - sparsepilot/propagation/uav.py
        - sparsepilot/scene/__init__.py
        - sparsepilot/scene/build.py
        - sparsepilot/scene/export.py
        - sparsepilot/scene/features.py
        - sparsepilot/scene/footprints.py
        - sparsepilot/scene/heights.py
        - sparsepilot/scene/importer.py
        - sparsepilot/scene/mesh.py
        - sparsepilot/scene/osm.py
        - sparsepilot/scene/preview.py
        - sparsepilot/scene/sites.py
        - sparsepilot/studies/belief_configs.py
        - sparsepilot/studies/belief_training.py
        - sparsepilot/studies/experiment_configs.py
        - sparsepilot/studies/experiment_training.py
        - sparsepilot/studies/profile_training.py
        - sparsepilot/studies/placements.py
        - sparsepilot/studies/profiles.py
        - sparsepilot/studies/result.py
        - sparsepilot/agents/actions.py
        - sparsepilot/agents/warm_start.py
        - sparsepilot/artifacts.py
        - sparsepilot/cities.py
        - sparsepilot/config
        - sparsepilot/frame.py
        - sparsepilot/itu.py
        - sparsepilot/methods.py
        - sparsepilot/agents/baselines.py
      params:
        - pipeline/params.yaml:
            - sac
            - episode
            - probing
            - belief
            - reward
            - radio
            - coverage
            - perfect_information
            - tuned
            - belief_value
        - pipeline/profiles/${profile}.yaml:
            - sac
            - episode
            - probing
            - belief
            - reward
            - radio
            - coverage
            - perfect_information
            - tuned
            - belief_value
      outs:
        - artifacts/experiments/belief-value-${item}/models

  belief-value:                     # the belief's value per configuration
    foreach: ${belief_value}
    do:
      cmd: sparsepilot eval --study belief-value --belief-config ${item} --profile ${profile}
      deps:
        - artifacts/scenes/${sac.train_city}
        - artifacts/radiomaps/${sac.train_city}
        - artifacts/experiments/belief-value-${item}/models
        - pipeline/profiles
        - sparsepilot/env
        - sparsepilot/logs
        - sparsepilot/probing
        - sparsepilot/agents/__init__.py
        - sparsepilot/agents/baselines.py
        - sparsepilot/cli/common.py
        - sparsepilot/cli/evaluate.py
        - sparsepilot/evaluation/__init__.py
        - sparsepilot/evaluation/methods.py
        - sparsepilot/evaluation/metrics.py
        - sparsepilot/evaluation/rollout.py
        - sparsepilot/evaluation/stage.py
        - sparsepilot/evaluation/stats.py
        - sparsepilot/evaluation/studies.py
        - sparsepilot/evaluation/tables.py
        - sparsepilot/propagation/__init__.py
        - sparsepilot/propagation/antenna.py
        - sparsepilot/propagation/cache.py
        - sparsepilot/propagation/converged.py
        - sparsepilot/propagation/embree_engine.py
        - sparsepilot/propagation/engines.py
        - sparsepilot/propagation/factory.py
        - sparsepilot/propagation/geometry.py
        - sparsepilot/propagation/grid.py
        - sparsepilot/propagation/interaction.py
        - sparsepilot/propagation/kernels.py
        - sparsepilot/propagation/lookup.py
        - sparsepilot/propagation/materials.py
        - sparsepilot/propagation/paper.py
        - sparsepilot/propagation/radiomap.py
        - sparsepilot/propagation/sionna_engine.py
        - sparsepilot/propagation/solver.py
        - sparsepilot/propagation/transmitter.py
        - sparsepilot/propagation/uav.py
        - sparsepilot/scene/__init__.py
        - sparsepilot/scene/build.py
        - sparsepilot/scene/export.py
        - sparsepilot/scene/features.py
        - sparsepilot/scene/footprints.py
        - sparsepilot/scene/heights.py
        - sparsepilot/scene/importer.py
        - sparsepilot/scene/mesh.py
        - sparsepilot/scene/osm.py
        - sparsepilot/scene/preview.py
        - sparsepilot/scene/sites.py
        - sparsepilot/studies/belief_configs.py
        - sparsepilot/studies/belief_contrasts.py
        - sparsepilot/studies/belief_value.py
        - sparsepilot/studies/experiment_configs.py
        - sparsepilot/studies/profiles.py
        - sparsepilot/studies/registry.py
        - sparsepilot/studies/result.py
        - sparsepilot/agents/actions.py
        - sparsepilot/artifacts.py
        - sparsepilot/cities.py
        - sparsepilot/config
        - sparsepilot/frame.py
        - sparsepilot/itu.py
        - sparsepilot/methods.py
        - sparsepilot/records.py
        - sparsepilot/evaluation/oracle.py
        - sparsepilot/studies/placements.py
        - sparsepilot/planning
        - sparsepilot/agents/sac.py
        - sparsepilot/agents/features.py
        - sparsepilot/agents/warm_start.py
      params:
        - pipeline/params.yaml:
            - sac
            - episode
            - probing
            - belief
            - reward
            - radio
            - coverage
            - eval
            - belief_value
        - pipeline/profiles/${profile}.yaml:
            - sac
            - episode
            - probing
            - belief
            - reward
            - radio
            - coverage
            - eval
            - belief_value
      outs:
        - artifacts/eval/belief-value/${item}

  experiment-models:                # the experiments' trainings, per experiment
    foreach: ${experiments}
    do:
      cmd: sparsepilot train --experiment ${item} --profile ${profile}
      deps:
        - artifacts/scenes/${sac.train_city}
        - artifacts/radiomaps/${sac.train_city}
        - artifacts/uav-maps/${sac.train_city}/lattice-${radio.fidelity}.json
        - artifacts/models/sparsepilot
        - pipeline/profiles
        - sparsepilot/evaluation/__init__.py
        - sparsepilot/evaluation/oracle.py
        - sparsepilot/env
        - sparsepilot/planning
        - sparsepilot/probing
        - sparsepilot/agents/__init__.py
        - sparsepilot/agents/sac.py
        - sparsepilot/agents/features.py
        - sparsepilot/agents/train.py
        - sparsepilot/cli/common.py
        - sparsepilot/cli/train.py
        - sparsepilot/propagation/__init__.py
        - sparsepilot/propagation/antenna.py
        - sparsepilot/propagation/cache.py
        - sparsepilot/propagation/converged.py
        - sparsepilot/propagation/embree_engine.py
        - sparsepilot/propagation/engines.py
        - sparsepilot/propagation/factory.py
        - sparsepilot/propagation/geometry.py
        - sparsepilot/propagation/grid.py
        - sparsepilot/propagation/interaction.py
        - sparsepilot/propagation/kernels.py
        - sparsepilot/propagation/lookup.py
        - sparsepilot/propagation/materials.py
        - sparsepilot/propagation/paper.py
        - sparsepilot/propagation/radiomap.py
        - sparsepilot/propagation/sionna_engine.py
        - sparsepilot/propagation/solver.py
        - sparsepilot/propagation/transmitter.py
        - sparsepilot/propagation/uav.py
        - sparsepilot/scene/__init__.py
        - sparsepilot/scene/build.py
        - sparsepilot/scene/export.py
        - sparsepilot/scene/features.py
        - sparsepilot/scene/footprints.py
        - sparsepilot/scene/heights.py
        - sparsepilot/scene/importer.py
        - sparsepilot/scene/mesh.py
        - sparsepilot/scene/osm.py
        - sparsepilot/scene/preview.py
        - sparsepilot/scene/sites.py
        - sparsepilot/studies/belief_configs.py
        - sparsepilot/studies/belief_training.py
        - sparsepilot/studies/experiment_configs.py
        - sparsepilot/studies/experiment_training.py
        - sparsepilot/studies/profile_training.py
        - sparsepilot/studies/placements.py
        - sparsepilot/studies/profiles.py
        - sparsepilot/studies/result.py
        - sparsepilot/agents/actions.py
        - sparsepilot/agents/warm_start.py
        - sparsepilot/artifacts.py
        - sparsepilot/cities.py
        - sparsepilot/config
        - sparsepilot/frame.py
        - sparsepilot/itu.py
        - sparsepilot/methods.py
        - sparsepilot/agents/baselines.py
      params:
        - pipeline/params.yaml:
            - sac
            - episode
            - probing
            - belief
            - reward
            - radio
            - coverage
            - perfect_information
            - tuned
            - experiment
        - pipeline/profiles/${profile}.yaml:
            - sac
            - episode
            - probing
            - belief
            - reward
            - radio
            - coverage
            - perfect_information
            - tuned
            - experiment
      outs:
        - artifacts/experiments/experiment-${item}/models

  experiment:                       # an experiment's evaluation in its cities
    foreach: ${experiments}
    do:
      cmd: sparsepilot eval --study experiment --experiment ${item} --profile ${profile}
      deps:
        - artifacts/scenes
        - artifacts/radiomaps
        - artifacts/experiments/experiment-${item}/models
        - pipeline/profiles
        - sparsepilot/env
        - sparsepilot/logs
        - sparsepilot/probing
        - sparsepilot/agents/__init__.py
        - sparsepilot/agents/baselines.py
        - sparsepilot/cli/common.py
        - sparsepilot/cli/evaluate.py
        - sparsepilot/evaluation/__init__.py
        - sparsepilot/evaluation/methods.py
        - sparsepilot/evaluation/metrics.py
        - sparsepilot/evaluation/rollout.py
        - sparsepilot/evaluation/stage.py
        - sparsepilot/evaluation/stats.py
        - sparsepilot/evaluation/studies.py
        - sparsepilot/evaluation/tables.py
        - sparsepilot/propagation/__init__.py
        - sparsepilot/propagation/antenna.py
        - sparsepilot/propagation/cache.py
        - sparsepilot/propagation/converged.py
        - sparsepilot/propagation/embree_engine.py
        - sparsepilot/propagation/engines.py
        - sparsepilot/propagation/factory.py
        - sparsepilot/propagation/geometry.py
        - sparsepilot/propagation/grid.py
        - sparsepilot/propagation/interaction.py
        - sparsepilot/propagation/kernels.py
        - sparsepilot/propagation/lookup.py
        - sparsepilot/propagation/materials.py
        - sparsepilot/propagation/paper.py
        - sparsepilot/propagation/radiomap.py
        - sparsepilot/propagation/sionna_engine.py
        - sparsepilot/propagation/solver.py
        - sparsepilot/propagation/transmitter.py
        - sparsepilot/propagation/uav.py
        - sparsepilot/scene/__init__.py
        - sparsepilot/scene/build.py
        - sparsepilot/scene/export.py
        - sparsepilot/scene/features.py
        - sparsepilot/scene/footprints.py
        - sparsepilot/scene/heights.py
        - sparsepilot/scene/importer.py
        - sparsepilot/scene/mesh.py
        - sparsepilot/scene/osm.py
        - sparsepilot/scene/preview.py
        - sparsepilot/scene/sites.py
        - sparsepilot/studies/belief_configs.py
        - sparsepilot/studies/experiment_configs.py
        - sparsepilot/studies/experiments.py
        - sparsepilot/studies/profiles.py
        - sparsepilot/studies/registry.py
        - sparsepilot/studies/result.py
        - sparsepilot/agents/actions.py
        - sparsepilot/artifacts.py
        - sparsepilot/cities.py
        - sparsepilot/config
        - sparsepilot/frame.py
        - sparsepilot/itu.py
        - sparsepilot/methods.py
        - sparsepilot/records.py
        - sparsepilot/evaluation/oracle.py
        - sparsepilot/evaluation/gaps.py
        - sparsepilot/studies/placements.py
        - sparsepilot/planning
        - sparsepilot/agents/sac.py
        - sparsepilot/agents/features.py
        - sparsepilot/agents/warm_start.py
      params:
        - pipeline/params.yaml:
            - sac
            - episode
            - probing
            - belief
            - reward
            - radio
            - coverage
            - eval
            - experiment
            - perfect_information
            - planning
        - pipeline/profiles/${profile}.yaml:
            - sac
            - episode
            - probing
            - belief
            - reward
            - radio
            - coverage
            - eval
            - experiment
            - perfect_information
            - planning
      outs:
        - artifacts/eval/experiment/${item}

  experiments-summary:              # every experiment beside the default and the paper's pattern
    cmd: sparsepilot eval --study experiments-summary
    deps:
      - artifacts/eval/experiment
      - pipeline/paper.yaml
      - pipeline/profiles
      - sparsepilot/studies/belief_configs.py
      - sparsepilot/studies/experiment_configs.py
      - sparsepilot/studies/experiments.py
      - sparsepilot/studies/experiments_summary.py
      - sparsepilot/studies/profiles.py
      - sparsepilot/studies/registry.py
      - sparsepilot/studies/result.py
      - sparsepilot/agents/__init__.py
      - sparsepilot/agents/baselines.py
      - sparsepilot/cities.py
      - sparsepilot/cli/common.py
      - sparsepilot/cli/evaluate.py
      - sparsepilot/config/__init__.py
      - sparsepilot/config/loading.py
      - sparsepilot/config/messages.py
      - sparsepilot/config/schema.py
      - sparsepilot/env/__init__.py
      - sparsepilot/env/episode.py
      - sparsepilot/env/imperfections.py
      - sparsepilot/env/network.py
      - sparsepilot/env/reward.py
      - sparsepilot/env/sparsepilot_env.py
      - sparsepilot/env/view.py
      - sparsepilot/evaluation/__init__.py
      - sparsepilot/evaluation/methods.py
      - sparsepilot/evaluation/metrics.py
      - sparsepilot/evaluation/rollout.py
      - sparsepilot/evaluation/stage.py
      - sparsepilot/evaluation/stats.py
      - sparsepilot/evaluation/studies.py
      - sparsepilot/evaluation/tables.py
      - sparsepilot/frame.py
      - sparsepilot/itu.py
      - sparsepilot/logs/__init__.py
      - sparsepilot/logs/layout.py
      - sparsepilot/logs/reader.py
      - sparsepilot/logs/schemas.py
      - sparsepilot/logs/writer.py
      - sparsepilot/methods.py
      - sparsepilot/probing/__init__.py
      - sparsepilot/probing/belief.py
      - sparsepilot/probing/cells.py
      - sparsepilot/probing/measure.py
      - sparsepilot/probing/strategies.py
      - sparsepilot/propagation/__init__.py
      - sparsepilot/propagation/antenna.py
      - sparsepilot/propagation/cache.py
      - sparsepilot/propagation/converged.py
      - sparsepilot/propagation/embree_engine.py
      - sparsepilot/propagation/engines.py
      - sparsepilot/propagation/factory.py
      - sparsepilot/propagation/geometry.py
      - sparsepilot/propagation/grid.py
      - sparsepilot/propagation/interaction.py
      - sparsepilot/propagation/kernels.py
      - sparsepilot/propagation/lookup.py
      - sparsepilot/propagation/materials.py
      - sparsepilot/propagation/paper.py
      - sparsepilot/propagation/radiomap.py
      - sparsepilot/propagation/sionna_engine.py
      - sparsepilot/propagation/solver.py
      - sparsepilot/propagation/transmitter.py
      - sparsepilot/propagation/uav.py
      - sparsepilot/records.py
      - sparsepilot/scene/__init__.py
      - sparsepilot/scene/build.py
      - sparsepilot/scene/export.py
      - sparsepilot/scene/features.py
      - sparsepilot/scene/footprints.py
      - sparsepilot/scene/heights.py
      - sparsepilot/scene/importer.py
      - sparsepilot/scene/mesh.py
      - sparsepilot/scene/osm.py
      - sparsepilot/scene/preview.py
      - sparsepilot/scene/sites.py
      - sparsepilot/agents/actions.py
      - sparsepilot/artifacts.py
      - sparsepilot/evaluation/oracle.py
      - sparsepilot/evaluation/gaps.py
      - sparsepilot/studies/placements.py
      - sparsepilot/planning
      - sparsepilot/agents/sac.py
      - sparsepilot/agents/features.py
      - sparsepilot/agents/warm_start.py
    outs:
      - artifacts/eval/experiments-summary

  belief-value-summary:             # the belief's value across the configurations
    cmd: sparsepilot eval --study belief-value-summary
    deps:
      - artifacts/eval/belief-value
      - pipeline/profiles
      - sparsepilot/cli/common.py
      - sparsepilot/cli/evaluate.py
      - sparsepilot/env/__init__.py
      - sparsepilot/env/imperfections.py
      - sparsepilot/env/network.py
      - sparsepilot/evaluation/__init__.py
      - sparsepilot/evaluation/metrics.py
      - sparsepilot/evaluation/stats.py
      - sparsepilot/evaluation/studies.py
      - sparsepilot/evaluation/tables.py
      - sparsepilot/studies/belief_configs.py
      - sparsepilot/studies/belief_contrasts.py
      - sparsepilot/studies/belief_summary.py
      - sparsepilot/studies/experiment_configs.py
      - sparsepilot/studies/profiles.py
      - sparsepilot/studies/registry.py
      - sparsepilot/studies/result.py
      - sparsepilot/artifacts.py
      - sparsepilot/cities.py
      - sparsepilot/config
      - sparsepilot/frame.py
      - sparsepilot/itu.py
      - sparsepilot/methods.py
      - sparsepilot/records.py
    outs:
      - artifacts/eval/belief-value-summary

  twin-parity:                      # our UAV maps against Sionna RT on the original scene XML
    cmd: sparsepilot eval --study twin-parity --profile ${profile}
    deps:
      - artifacts/scenes/raleigh
      - artifacts/scenes/boston
      - sparsepilot/cli/common.py
      - sparsepilot/cli/evaluate.py
      - sparsepilot/env/__init__.py
      - sparsepilot/env/imperfections.py
      - sparsepilot/env/network.py
      - sparsepilot/evaluation/__init__.py
      - sparsepilot/evaluation/metrics.py
      - sparsepilot/evaluation/stats.py
      - sparsepilot/evaluation/studies.py
      - sparsepilot/evaluation/tables.py
      - sparsepilot/propagation/__init__.py
      - sparsepilot/propagation/antenna.py
      - sparsepilot/propagation/cache.py
      - sparsepilot/propagation/converged.py
      - sparsepilot/propagation/embree_engine.py
      - sparsepilot/propagation/engines.py
      - sparsepilot/propagation/factory.py
      - sparsepilot/propagation/geometry.py
      - sparsepilot/propagation/grid.py
      - sparsepilot/propagation/interaction.py
      - sparsepilot/propagation/kernels.py
      - sparsepilot/propagation/materials.py
      - sparsepilot/propagation/original_scene.py
      - sparsepilot/propagation/paper.py
      - sparsepilot/propagation/parity.py
      - sparsepilot/propagation/radiomap.py
      - sparsepilot/propagation/sionna_engine.py
      - sparsepilot/propagation/solver.py
      - sparsepilot/propagation/transmitter.py
      - sparsepilot/propagation/uav.py
      - sparsepilot/scene/__init__.py
      - sparsepilot/scene/build.py
      - sparsepilot/scene/export.py
      - sparsepilot/scene/features.py
      - sparsepilot/scene/footprints.py
      - sparsepilot/scene/heights.py
      - sparsepilot/scene/importer.py
      - sparsepilot/scene/mesh.py
      - sparsepilot/scene/osm.py
      - sparsepilot/scene/preview.py
      - sparsepilot/scene/sites.py
      - sparsepilot/studies/belief_configs.py
      - sparsepilot/studies/experiment_configs.py
      - sparsepilot/studies/profiles.py
      - sparsepilot/studies/registry.py
      - sparsepilot/studies/result.py
      - sparsepilot/studies/twin_parity.py
      - sparsepilot/artifacts.py
      - sparsepilot/cities.py
      - sparsepilot/frame.py
      - sparsepilot/itu.py
      - sparsepilot/methods.py
      - sparsepilot/records.py
      - sparsepilot/config
    params:
      - pipeline/params.yaml:
          - radio
          - coverage
          - twin_parity
      - pipeline/profiles/${profile}.yaml:
          - radio
          - coverage
          - twin_parity
    outs:
      - artifacts/eval/twin-parity

  figures:
    cmd: sparsepilot figures --out paper_figures --profile ${profile}
    deps:
      - artifacts/eval
      - artifacts/models
      - artifacts/logs/cross-city
      - artifacts/radiomaps/${sac.train_city}
      - sparsepilot/figures
      - sparsepilot/env
      - sparsepilot/evaluation
      - sparsepilot/logs
      - sparsepilot/propagation
      - sparsepilot/scene
      - sparsepilot/methods.py
      - sparsepilot/records.py
      - sparsepilot/cli/figures.py
      - sparsepilot/cli/common.py
      - sparsepilot/artifacts.py
      - sparsepilot/cities.py
      - sparsepilot/config
      - sparsepilot/frame.py
      - sparsepilot/itu.py
    params:
      - pipeline/params.yaml:
          - radio
      - pipeline/profiles/${profile}.yaml:
          - radio
    outs:
      - paper_figures:
          cache: false

  report:
    cmd: sparsepilot report --out REPRODUCTION.md --figures paper_figures
    deps:
      - artifacts/eval
      - artifacts/models
      - paper_figures
      - pipeline/paper.yaml
      - pipeline/previous/REPRODUCTION.md
      - sparsepilot/report
      - sparsepilot/env
      - sparsepilot/evaluation
      - sparsepilot/methods.py
      - sparsepilot/records.py
      - sparsepilot/cli/report.py
      - sparsepilot/cli/common.py
      - sparsepilot/artifacts.py
      - sparsepilot/cities.py
      - sparsepilot/config
      - sparsepilot/frame.py
      - sparsepilot/itu.py
    outs:
      - REPRODUCTION.md:
          cache: false

metrics:
  - artifacts/eval/cross-city/metrics
  - artifacts/eval/probing/metrics
  - artifacts/eval/horizon/metrics
  - artifacts/eval/budget/metrics
  - artifacts/eval/robustness/metrics

plots:
  - cross_city:                     # the cross-city bars: each method's coverage averaged over the cities
      template: bar_horizontal
      x: coverage_mean
      y:
        artifacts/eval/cross-city/average.csv: method
  - training_reward:
      template: linear
      x: step
      y:
        artifacts/models/sparsepilot/seed-0/episodes.csv: episode_reward
        artifacts/models/sparsepilot-random/seed-0/episodes.csv: episode_reward
  - training_losses:
      template: linear
      x: step
      y:
        artifacts/models/sparsepilot/seed-0/updates.csv: [actor_loss, critic_loss]
        artifacts/models/sparsepilot-random/seed-0/updates.csv: [actor_loss, critic_loss]
  - horizon:
      template: linear
      x: horizon
      y:
        artifacts/eval/horizon/average.csv: [coverage_mean, measurements_mean]
  - budget:
      template: scatter
      x: measurements_mean
      y:
        artifacts/eval/budget/summary.csv: coverage_mean
  - robustness:
      template: linear
      x: level
      y:
        artifacts/eval/robustness/summary.csv: coverage_mean
