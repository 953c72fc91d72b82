"""The design-search baselines of the benchmark (Optuna samplers, Stable-Baselines3 agents, the
equal-budget comparison and the reference scores), beside the package, not part of it: nothing
in ``crash_env`` imports them (the import contract of pyproject.toml).

Run each from the repository root as a module:

    python -m agents.optuna_search --sampler tpe --n-trials 200
    python -m agents.train_sb3 configs/agents/ppo.yaml
    python -m agents.evaluate --budget 200 --seeds 0 1 2
    python -m agents.reference                 # the benchmark's reference scores

Import order (one direction): ``evaluate`` and ``reference`` stand on ``common`` (the shared
search runner and the seed statistics), which stands on ``optuna_search``; ``evaluate`` also
drives ``train_sb3``.
"""
