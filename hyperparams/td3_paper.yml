# Generated from the module npst3_gym.sb3.hyperparams.td3_paper by `python -m tools.hyperparams_yaml`:
# do not edit; edit the module and run the tool (a test checks that this file is up to date).
# The paper's TD3 settings for every env id (``--conf-file npst3_gym.sb3.hyperparams.td3_paper``); see td3.py.
# python -m rl_zoo3.train --algo td3 --env NPST3-Point-v0 --gym-packages npst3_gym --conf-file hyperparams/td3_paper.yml
NPST3-Point-v0:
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
NPST3-Panda-v0:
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
NPST3-TEO-v0:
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
