"""Configs: small hand-written files, checked strictly; every mistake one line naming it."""

from __future__ import annotations

import pytest

from slip_gym.cli import main
from slip_gym.compare.config import load_compare_config
from slip_gym.config import load_yaml


def _bomb(levels: int = 9, width: int = 9) -> str:
    lines = ["name: bomb", "agents:", "  deadbeat:", "    overrides:", "      n_scan: ["]
    lines.append("        &a0 [" + ", ".join(["x"] * width) + "],")
    for i in range(1, levels):
        lines.append(f"        &a{i} [" + ", ".join([f"*a{i - 1}"] * width) + "],")
    lines.append("      ]")
    return "\n".join(lines) + "\n"


def test_alias_bomb_is_refused_at_the_first_anchor(tmp_path, capsys):
    path = tmp_path / "bomb.yaml"
    path.write_text(_bomb())
    with pytest.raises(ValueError, match=r"bomb\.yaml: line 6: YAML anchor &a0 not allowed"):
        load_compare_config(path)
    assert main(["compare", "--config", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "bomb.yaml" in err


def test_aliases_alone_are_refused():
    from slip_gym.config import parse_yaml

    with pytest.raises(ValueError, match=r"alias \*a"):
        parse_yaml("a: 1\nb: *a\n", "x.yaml")


def test_yaml_1_2_floats():
    from slip_gym.config import parse_yaml

    assert parse_yaml("lr: 3e-4\nm: -1.5E+2\nn: 12\nname: x3e4") == {
        "lr": 3e-4, "m": -150.0, "n": 12, "name": "x3e4"}


def test_syntax_error_names_file_and_line(tmp_path, capsys):
    path = tmp_path / "broken.yaml"
    path.write_text("agents:\n  deadbeat: {kind: deadbeat\n")
    with pytest.raises(ValueError, match=r"broken\.yaml: line \d+"):
        load_yaml(path)
    assert main(["compare", "--config", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "broken.yaml" in err
