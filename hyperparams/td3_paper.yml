# rl_zoo3 TD3 hyperparameters: the NPST3 paper's Table 1 in SB3 terms (the paper network, for a GPU).
# Same entries as npst3_gym.sb3.hyperparams.td3_paper. Actions are in units of AR = 30 mm:
# action noise N(0, 0.02 RT = 6 mm) -> 0.2, target policy noise 0.002 RT = 0.6 mm -> 0.02.
NPST3-Point-v0: &paper
  n_timesteps: 122500
  policy: npst3_gym.sb3.policies.NPST3Policy
  policy_kwargs: {preset: paper}
  learning_rate: 1.0e-05
  buffer_size: 10000
  batch_size: 64
  gamma: 0.99
  tau: 0.001
  policy_delay: 2
  learning_starts: 2450
  train_freq: 1
  gradient_steps: 1
  noise_type: normal
  noise_std: 0.2
  target_policy_noise: 0.02
  target_noise_clip: 0.5
  callback: npst3_gym.sb3.callbacks.LossTermsCallback
  monitor_kwargs: dict(info_keywords=('end_error_mm', 'mean_position_error_mm'))
NPST3-Panda-v0: *paper
NPST3-TEO-v0: *paper
