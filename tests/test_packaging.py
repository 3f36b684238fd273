"""The wheel installs one import name, ``slip_gym``, with the agents, controllers and
configs folders of the repository mapped under it, and builds without a warning from the
build backend."""

import re
import zipfile
from pathlib import Path

from slip_gym.cli import main

ROOT = Path(__file__).resolve().parent.parent


def test_wheel_claims_only_slip_gym(built_wheel):
    wheel, output = built_wheel
    # setuptools' warnings (a deprecated license table, a data folder outside the packages
    # configuration, ...) name their class: SetuptoolsDeprecationWarning, BuildBackendWarning
    warned = [line.strip() for line in output.splitlines() if re.search(r"\w*Warning\b", line)]
    assert not warned, warned
    names = zipfile.ZipFile(wheel).namelist()
    top = {n.split("/")[0] for n in names}
    assert {t for t in top if not t.endswith(".dist-info")} == {"slip_gym"}
    for expected in ("slip_gym/agents/deadbeat.py", "slip_gym/controllers/running.py",
                     "slip_gym/configs/slip/g1.yaml", "slip_gym/configs/agents/ppo.yaml",
                     "slip_gym/hyperparams/ppo.yml", "slip_gym/py.typed"):
        assert expected in names, expected
    for compiled in ("slip_gym/agents/_mlp", "slip_gym/controllers/_wbc"):
        assert any(n.startswith(compiled) and n.endswith(".so") for n in names), compiled
    assert "slip_gym-0.1.0.dist-info/licenses/LICENSE" in names
    assert not [n for n in names if n.startswith("tests/") or "/tests/" in n]


def test_top_level_folders_import_under_slip_gym():
    import slip_gym.agents
    import slip_gym.configs
    import slip_gym.controllers
    from slip_gym.config import CONFIG_DIR
    from slip_gym.hyperparams import HYPERPARAMS_DIR

    assert Path(slip_gym.agents.__file__).parent == ROOT / "agents"
    assert Path(slip_gym.controllers.__file__).parent == ROOT / "controllers"
    assert CONFIG_DIR == ROOT / "configs"
    assert (CONFIG_DIR / "slip" / "human.yaml").is_file()
    assert HYPERPARAMS_DIR == ROOT / "hyperparams"


def test_zoo_config_prints_the_installed_hyperparameters(capsys):
    assert main(["zoo-config"]) == 0
    (line,) = capsys.readouterr().out.splitlines()
    assert Path(line) == ROOT / "hyperparams" / "ppo.yml"
    assert "slip_gym/SlipReturnMap-v0:" in Path(line).read_text(encoding="utf-8")
    assert main(["zoo-config", "--algo", "sac"]) == 2
    assert "'sac'" in capsys.readouterr().err
