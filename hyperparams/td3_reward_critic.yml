# rl_zoo3 TD3 hyperparameters for the npst3-gym envs: the CPU profile with the reward critic.
# Same entries as the Python module npst3_gym.sb3.hyperparams.td3_reward_critic (a test keeps them equal).
# The critic computes the known step reward exactly and learns the rest (docs/results.md, "Stock TD3"); the
# RewardCriticSetup callback gives it the training env's style. TD3 with it: held-out gain 0.543 on happy at 10,000
# steps; about a third of the CPU profile's updates per second.
# python -m rl_zoo3.train --algo td3 --env NPST3-Point-v0 --gym-packages npst3_gym --conf-file hyperparams/td3_reward_critic.yml
NPST3-Point-v0: &reward_critic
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
NPST3-Panda-v0: *reward_critic
NPST3-TEO-v0: *reward_critic
