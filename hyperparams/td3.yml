# Generated from the module npst3_gym.sb3.hyperparams.td3 by `python -m tools.hyperparams_yaml`:
# do not edit; edit the module and run the tool (a test checks that this file is up to date).
# TD3 hyperparameters for rl_zoo3, one entry per env id (``--conf-file npst3_gym.sb3.hyperparams.td3``).
# python -m rl_zoo3.train --algo td3 --env NPST3-Point-v0 --gym-packages npst3_gym --conf-file hyperparams/td3.yml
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
  env_wrapper:
  - npst3_gym.envs.wrappers.EnvOptions: {action_mode: residual, time_feature: true}
  callback: [npst3_gym.sb3.callbacks.LossTermsCallback, npst3_gym.sb3.callbacks.RewardCriticSetup]
  monitor_kwargs: dict(info_keywords=('end_error_mm', 'mean_position_error_mm'))
NPST3-Panda-v0:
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
  env_wrapper:
  - npst3_gym.envs.wrappers.EnvOptions: {action_mode: residual, time_feature: true}
  callback: [npst3_gym.sb3.callbacks.LossTermsCallback, npst3_gym.sb3.callbacks.RewardCriticSetup]
  monitor_kwargs: dict(info_keywords=('end_error_mm', 'mean_position_error_mm'))
NPST3-TEO-v0:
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
  env_wrapper:
  - npst3_gym.envs.wrappers.EnvOptions: {action_mode: residual, time_feature: true}
  callback: [npst3_gym.sb3.callbacks.LossTermsCallback, npst3_gym.sb3.callbacks.RewardCriticSetup]
  monitor_kwargs: dict(info_keywords=('end_error_mm', 'mean_position_error_mm'))
