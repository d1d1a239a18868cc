"""rl_zoo3 hyperparameter modules (``--conf-file npst3_gym.hyperparams.td3``)."""
