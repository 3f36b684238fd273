"""Names that become paths are identifiers; a key or a variant name given twice is an
error naming the file, the line and the key."""

from __future__ import annotations

import pytest

from slip_gym.cli import main
from slip_gym.compare import AgentSpec
from slip_gym.compare.config import VariantSpec, load_compare_config
from slip_gym.config import check_identifier, load_yaml, parse_yaml

HOSTILE = ["../../../x", "/tmp/abs", "a/b", "..", ".hidden", "", "a\\b", "x\n", "é", "a b",
           "x" * 65]


@pytest.mark.parametrize("name", HOSTILE)
def test_path_like_names_are_refused(name):
    with pytest.raises(ValueError, match="letters, digits"):
        check_identifier(name, "agents: the agent name")
    with pytest.raises(ValueError, match="agent name"):
        AgentSpec(name, "deadbeat")
    with pytest.raises(ValueError, match="variant name"):
        VariantSpec(name)


@pytest.mark.parametrize("name", ["deadbeat", "ppo_g1", "mass_x0.9", "speed-noise-0.05", "A1"])
def test_identifiers_pass(name):
    assert check_identifier(name, "x") == name
    assert AgentSpec(name, "deadbeat").name == name


def _write(tmp_path, text):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    return path


def test_compare_refuses_a_path_as_agent_name_before_any_work(tmp_path, capsys, monkeypatch):
    work = tmp_path / "a" / "b" / "c"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    config = _write(work, "agents:\n  ../../../escaped: {kind: deadbeat}\nseeds: 1\n"
                          "episodes: 1\nstrides: 2\nbackend: serial\n")
    assert main(["compare", "--config", str(config), "--out", "out", "--quiet"]) == 2
    err = capsys.readouterr().err
    assert str(config) in err and "agent name" in err and "../../../escaped" in err
    assert sorted(p.name for p in work.iterdir()) == ["c.yaml"]  # no artifacts, no out
    assert not list(tmp_path.glob("escaped*"))


def test_compare_refuses_a_path_as_variant_name(tmp_path):
    config = _write(tmp_path, "agents: {deadbeat: {}}\nvariants:\n  - {name: nominal}\n"
                              "  - {name: /tmp/somewhere}\n")
    with pytest.raises(ValueError, match=r"c\.yaml: variants\[1\]\.name must be"):
        load_compare_config(config)


def test_duplicate_agent_key_names_file_line_and_key(tmp_path):
    config = _write(tmp_path, "agents:\n  deadbeat: {}\n  deadbeat: {kind: raibert}\n")
    with pytest.raises(ValueError, match=r"c\.yaml: line 3: duplicate key 'deadbeat' "
                                         r"\(first given on line 2\)"):
        load_compare_config(config)


@pytest.mark.parametrize("text, line, key", [
    ("a: 1\nb:\n  c: 2\n  c: 3\n", 4, "c"),                    # nested
    ("a:\n  - {x: 1, y: 2}\n  - {x: 1, x: 2}\n", 3, "x"),      # in a list
    ("seeds: 1\nstrides: 5\nseeds: 2\n", 3, "seeds"),          # top level
])
def test_duplicate_keys_at_any_depth(text, line, key):
    with pytest.raises(ValueError, match=rf"f\.yaml: line {line}: duplicate key '{key}'"):
        parse_yaml(text, "f.yaml")


def test_every_loaded_yaml_refuses_duplicates(tmp_path):
    path = _write(tmp_path, "params: {mass: 80}\nparams: {mass: 81}\n")
    with pytest.raises(ValueError, match="duplicate key 'params'"):
        load_yaml(path)
    from slip_gym.config import load_slip_config

    with pytest.raises(ValueError, match="duplicate key 'params'"):
        load_slip_config(path)


def test_duplicate_variant_names_name_file_and_line(tmp_path):
    config = _write(tmp_path, "agents: {deadbeat: {}}\nvariants:\n  - {name: nominal}\n"
                              "  - {name: soft, scale: {stiffness: 0.9}}\n"
                              "  - {name: soft, scale: {stiffness: 0.8}}\n")
    with pytest.raises(ValueError, match=r"c\.yaml: line 5: variants\[2\]\.name 'soft' "
                                         r"repeats variants\[1\]"):
        load_compare_config(config)
    from slip_gym.compare import CompareConfig

    with pytest.raises(ValueError, match="duplicate variant names"):
        CompareConfig(agents=(AgentSpec("deadbeat", "deadbeat"),),
                      variants=(VariantSpec("a"), VariantSpec("a")))
