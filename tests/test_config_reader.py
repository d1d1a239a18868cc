"""train-style's --td3-config is read by the zoo's one config reader (issue 26): YAML, a .py or a module."""

from pathlib import Path

from conftest import PROJECT
from npst3_gym.cli.main import _read_td3_config
from npst3_gym.sb3.zoo import config_entry


def test_td3_config_reads_yaml_and_py_zoo_configs_as_the_zoo_does(tmp_path):
    expected = config_entry("npst3_gym.sb3.hyperparams.td3", "NPST3-Point-v0")
    assert _read_td3_config(PROJECT / "hyperparams" / "td3.yml") == expected
    python = tmp_path / "mine.py"
    python.write_text("from npst3_gym.sb3.hyperparams.td3 import hyperparams\n")
    assert _read_td3_config(python) == expected
    settings = tmp_path / "settings.yaml"
    settings.write_text("batch_size: 64\n")
    assert _read_td3_config(Path(settings)) == {"batch_size": 64}
