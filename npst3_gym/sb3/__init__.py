"""The Stable-Baselines3 / rl_zoo3 plugin: the twin-conv policy, the loss-terms callback, the zoo
hyperparameters and wrapper, and style policies (actor files, SB3 zips). Imports the layers below
(``envs``, ``encoder``, ``motions``, ``core``), never ``learn`` or above."""
