"""No command writes outside its ``--out``, the ``artifacts`` folder and the system's
temporary folder, whatever the names in its config: each runs in a fresh folder deep
inside the test's own, with configs full of hostile names, and every file created
anywhere in the test's folder is listed afterwards."""

from __future__ import annotations

import tempfile
import uuid
from pathlib import Path

import pytest

from slip_gym.cli import main
from slip_gym.config import CONFIG_DIR


def _files(root: Path) -> set[Path]:
    return {p for p in root.rglob("*") if p.is_file() or p.is_symlink()}


@pytest.fixture
def work(tmp_path, monkeypatch):
    """``tmp_path/a/b/c/work`` as the current folder, a temporary folder of its own,
    and a SLIP set four folders up (a config may name a file anywhere)."""
    cwd = tmp_path / "a" / "b" / "c" / "work"
    cwd.mkdir(parents=True)
    monkeypatch.chdir(cwd)
    systmp = tmp_path / "systmp"
    systmp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(systmp))
    (tmp_path / "p.yaml").write_text((CONFIG_DIR / "slip" / "human.yaml").read_text())
    return tmp_path, cwd


def _run_inside(root: Path, argv: list[str], allowed: list[Path], code: int = 0) -> None:
    before = _files(root)
    assert main(argv) == code, argv
    allowed = [p.resolve() for p in allowed] + [Path(tempfile.gettempdir()).resolve()]
    created = sorted(p for p in _files(root) - before
                     if not any(p.resolve().is_relative_to(a) for a in allowed))
    assert not created, (argv, created)


HOSTILE_AGENTS = ["../../../escaped", "/tmp/slip-gym-escape-{}", "a/../../b", "..", "~",
                  ".hidden", "$HOME"]


@pytest.mark.parametrize("name", HOSTILE_AGENTS)
def test_compare_with_a_hostile_agent_or_variant_name_writes_nothing(work, name, capsys):
    root, cwd = work
    name = name.format(uuid.uuid4().hex)
    for body in (f"agents:\n  {name!r}: {{kind: deadbeat}}\n",
                 f"agents: {{deadbeat: {{}}}}\nvariants:\n  - {{name: {name!r}}}\n"):
        config = cwd / "c.yaml"
        config.write_text(body.replace("'", '"') + "seeds: 1\nepisodes: 1\nstrides: 2\n"
                          "backend: serial\n")
        _run_inside(root, ["compare", "--config", str(config), "--out", "out", "--quiet"],
                    [], code=2)
        assert "must be a name of letters" in capsys.readouterr().err
    if name.startswith("/"):
        assert not Path(name).exists()


def test_every_command_writes_only_into_its_outputs(work, capsys):
    root, cwd = work
    params = "../../../../p.yaml"  # a SLIP set named by a path that climbs out
    compare = cwd / "compare.yaml"
    compare.write_text(
        "agents:\n  db.v1: {kind: deadbeat}\n  raibert-2_x: {kind: raibert}\n"
        "variants:\n  - {name: nominal}\n  - {name: soft_k-0.9, scale: {stiffness: 0.9}}\n"
        f"params: {params}\nseeds: 1\nepisodes: 1\nstrides: 2\nbackend: serial\n"
        "latency_queries: 20\nbootstrap_reps: 20\nartifacts: cache/agents\n")
    _run_inside(root, ["compare", "--config", str(compare), "--out", "results/run",
                       "--quiet"], [cwd / "results" / "run", cwd / "cache" / "agents"])
    assert (cwd / "results" / "run" / "records" / "db.v1__soft_k-0.9.npz").is_file()
    _run_inside(root, ["train", "lookup_table", "--params", params, "--out", "agent",
                       "--quiet", "--eval-pairs", "20"], [cwd / "agent"])
    # the agent's config: its table small, the file named by a climbing path too
    (root / "a" / "table.yaml").write_text("n_speed: 5\nn_target: 5\n")
    _run_inside(root, ["train", "lookup_table", "--config", "../../../table.yaml",
                       "--out", "agent2", "--quiet", "--eval-pairs", "20"], [cwd / "agent2"])
    _run_inside(root, ["evaluate", "agent", "--params", params, "--n-pairs", "10",
                       "--episodes", "0", "--json", "figures/eval.json"],
                [cwd / "figures" / "eval.json"])
    (cwd / "dataset.yaml").write_text("chunk: 512\nworkers: 1\n")
    _run_inside(root, ["generate-data", "--out", "data/set.npz", "--config", "dataset.yaml",
                       "--n-valid", "20", "--quiet"], [cwd / "data" / "set.npz"])
    _run_inside(root, ["plot", "return-map", "--out", "plots", "--angles", "65", "70"],
                [cwd / "plots"])
    capsys.readouterr()
