"""rl_zoo3 hyperparameter modules (``--conf-file npst3_gym.sb3.hyperparams.td3``)."""
