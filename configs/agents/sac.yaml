# SAC on TrainCrash-v0 (python -m agents.train_sb3). Episodes of length 1: the bootstrap is always
# zeroed by done, so gamma has no effect; the first learning_starts simulations are random designs.
algo: sac
env:
  config: paper
  space: table4
  scenario: fixed
  failure_tcss: 1000.0
training:
  n_timesteps: 2048
  n_envs: 4
  seed: 0
  eval_freq: 512
  n_eval_episodes: 1
  checkpoint_freq: 1024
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
hyperparameters:         # passed to stable_baselines3.SAC
  policy: MlpPolicy
  learning_rate: 3.0e-4
  buffer_size: 20000
  learning_starts: 64
  batch_size: 64
  train_freq: 1
  gradient_steps: 1
  gamma: 0.99            # no effect on one-step episodes
  policy_kwargs: {net_arch: [64, 64]}
