"""Research beside the product (not in the wheel): the TD3 study (levers, the critic probe, greedy
diagnostics, reports), the loss studies, the budget curve and the search report, with their logs.

Run a study as a module from the project root: ``python -m research.td3_levers ...``. Research imports
npst3_gym; npst3_gym never imports research (an import-linter contract in pyproject.toml).
"""
