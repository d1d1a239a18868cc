"""Maintainer tools (not in the wheel): bundling policies, exporting the encoder, generating reports and the YAML
copies of the zoo configs. They import npst3_gym; npst3_gym never imports them (an import-linter contract)."""
