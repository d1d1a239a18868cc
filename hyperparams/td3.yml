# rl_zoo3 TD3 hyperparameters for the npst3-gym envs: the default profile.
# Same entries as the Python module npst3_gym.sb3.hyperparams.td3 (a test keeps them equal).
# python -m rl_zoo3.train --algo td3 --env NPST3-Point-v0 --gym-packages npst3_gym --conf-file hyperparams/td3.yml
# NPST3-Point-v0: the CPU profile with the reward critic (the TD3 study's winner, docs/results.md "Stock TD3"):
# the critic computes the known step reward exactly and learns the rest; the RewardCriticSetup callback gives it
# the training env's style. The robots: the CPU profile (their executed point misses the commanded one).
# The paper's Table 1 is hyperparams/td3_paper.yml. Actions are in units of AR = 30 mm.
NPST3-Point-v0:
  n_timesteps: 100000
  policy: npst3_gym.sb3.policies.NPST3Policy
  policy_kwargs: {preset: cpu, reward_critic: true}
  learning_rate: 0.001
  buffer_size: 200000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  policy_delay: 2
  learning_starts: 980
  train_freq: 1
  gradient_steps: 1
  noise_type: normal
  noise_std: 0.1
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  env_wrapper:  # env options through a wrapper, not env_kwargs: see npst3_gym/wrappers.py
  - npst3_gym.envs.wrappers.EnvOptions: {action_mode: residual, time_feature: true}
  callback:
  - npst3_gym.sb3.callbacks.LossTermsCallback
  - npst3_gym.sb3.callbacks.RewardCriticSetup
  monitor_kwargs: dict(info_keywords=('end_error_mm', 'mean_position_error_mm'))
NPST3-Panda-v0: &cpu
  n_timesteps: 100000
  policy: npst3_gym.sb3.policies.NPST3Policy
  policy_kwargs: {preset: cpu}
  learning_rate: 0.001
  buffer_size: 200000
  batch_size: 256
  gamma: 0.99
  tau: 0.005
  policy_delay: 2
  learning_starts: 980
  train_freq: 1
  gradient_steps: 1
  noise_type: normal
  noise_std: 0.1
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  env_wrapper:
  - npst3_gym.envs.wrappers.EnvOptions: {action_mode: residual, time_feature: true}
  callback: npst3_gym.sb3.callbacks.LossTermsCallback
  monitor_kwargs: dict(info_keywords=('end_error_mm', 'mean_position_error_mm'))
NPST3-TEO-v0: *cpu
