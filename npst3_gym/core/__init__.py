"""The numpy-only floor: motion conventions and constants, contents and their seeds, the loss, the
stepping rule, kinematic statistics, and the project's names. Nothing here imports torch, a simulator
or an RL library, and nothing here imports another npst3_gym layer."""
