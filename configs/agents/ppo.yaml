# PPO on TrainCrash-v0 (python -m agents.train_sb3). One step = one collision: every episode has length 1,
# so gamma and gae_lambda have no effect (advantage = reward - V(context)); each update uses
# n_steps * n_envs simulations.
algo: ppo
env:
  config: paper          # base scenario (paper, small or a YAML path)
  space: table4          # design space (table4, free or a YAML path)
  scenario: fixed        # fixed | random (contextual design)
  failure_tcss: 1000.0    # reward of a failed run: -failure_tcss
training:
  n_timesteps: 4096      # simulations used for learning (the RL Zoo's key)
  n_envs: 8              # designs simulated per batched call
  seed: 0
  eval_freq: 1024        # simulations between evaluations (0: no evaluation callback)
  n_eval_episodes: 1     # 1 suffices for the fixed scenario (deterministic); more for random
  checkpoint_freq: 2048  # simulations between checkpoints (0: none)
normalize:               # VecNormalize's arguments, as SB3 and the RL Zoo name them (default: rewards on)
  # Why: a scored paper run pays about -3 to -13, a failed one -failure_tcss = -1000. In a short
  # PPO run 3.9 % of the simulations failed (clipped actions pile up in the derailing corner),
  # ep_rew_mean fell to -110 and the value loss reached 1.7e4: the rare -1000s set the scale of
  # the value targets and the advantages. Scaling by the running std of the reward (one-step
  # episodes: the return is the reward) and clipping at clip_reward std keeps both O(1) while
  # failures stay the worst outcome. norm_obs: false, the context is already normalised to [-1, 1].
  # Alternative: env.penalty: worst (1.5 x the worst scored TCSS instead of a fixed 1000).
  norm_obs: false
  norm_reward: true
  clip_reward: 10.0
hyperparameters:         # passed to stable_baselines3.PPO
  policy: MlpPolicy
  learning_rate: 3.0e-4
  n_steps: 16            # per env: 16 x 8 = 128 simulations per update
  batch_size: 64
  n_epochs: 10
  gamma: 0.99            # no effect on one-step episodes
  gae_lambda: 1.0
  ent_coef: 0.0
  clip_range: 0.2
  policy_kwargs: {net_arch: [64, 64]}
