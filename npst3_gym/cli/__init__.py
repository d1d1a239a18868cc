"""The ``npst3-gym`` command line (:mod:`.main`) and the jobs it runs (:mod:`.demo`, :mod:`.stylize_job`)."""

from npst3_gym.cli.main import main

__all__ = ["main"]
