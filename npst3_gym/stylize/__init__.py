"""Stylizing motions with the trained pieces: offline (:mod:`.offline`, re-exported here), online
(:mod:`.online`), robot playback (:mod:`.playback`) and figures (:mod:`.plots`)."""

from npst3_gym.stylize.offline import METHODS, PolicyRunner, WindowStylizer, score, stylize, stylize_windows

__all__ = ["METHODS", "PolicyRunner", "WindowStylizer", "score", "stylize", "stylize_windows"]
