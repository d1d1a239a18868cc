"""``python -m npst3_gym`` runs the ``npst3-gym`` command line."""

from npst3_gym.cli import main

raise SystemExit(main())
