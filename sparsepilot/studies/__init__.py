"""The studies as library functions: what ``sparsepilot eval --study NAME`` runs.

Every study is one module with one function, ``run(params, layout, executor, request)``:
it reads its inputs from the artifact store, runs its tasks on the executor, writes its
artifact atomically with a manifest (the inputs' hashes, the parameters read, the package
version) and returns a :class:`~sparsepilot.studies.result.StudyResult`. Nothing here
prints or exits; :mod:`sparsepilot.studies.registry` names every study and runs one.

- :mod:`.evaluation`: the evaluation studies (cross-city, probing, fairness, ...);
- :mod:`.theory`: the paper's Lemma 1, Lemma 2 and Theorem 1 measured on rollouts;
- :mod:`.perfect_information`: the best blind deployments and the per-episode oracles;
- :mod:`.belief_value` and :mod:`.belief_summary`: SparsePilot against its twin trained
  without reports, per configuration (:mod:`.belief_configs`), and across them; the
  configurations' trainings are :mod:`.belief_training` (``sparsepilot train``);
- :mod:`.twin_parity`: our engine's UAV maps against Sionna RT's on the original scenes.
"""
