"""Output paths: a command replaces only what it wrote; results folders are swapped whole."""

from __future__ import annotations

import threading

import numpy as np
import pytest

from slip_gym import agents
from slip_gym.cli import main


def _project(tmp_path):
    """A folder of someone's work: must survive every refused command."""
    project = tmp_path / "project"
    (project / ".git").mkdir(parents=True)
    (project / ".git" / "HEAD").write_text("ref: refs/heads/main\n")
    (project / "paper.tex").write_text("\\documentclass{article}\n")
    return project


def _untouched(project):
    assert (project / "paper.tex").read_text() == "\\documentclass{article}\n"
    assert (project / ".git" / "HEAD").is_file()


def test_train_refuses_a_folder_of_other_files(tmp_path, capsys):
    project = _project(tmp_path)
    assert main(["train", "raibert", "--out", str(project), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert str(project) in err and "--force" in err
    _untouched(project)


def test_train_refuses_a_file(tmp_path, capsys):
    notes = tmp_path / "notes.txt"
    notes.write_text("keep me")
    assert main(["train", "raibert", "--out", str(notes), "--quiet"]) == 2
    assert str(notes) in capsys.readouterr().err
    assert notes.read_text() == "keep me"


def test_train_replaces_an_agent_and_force_replaces_anything(tmp_path):
    out = tmp_path / "agent"
    args = ["train", "raibert", "--out", str(out), "--quiet", "--eval-pairs", "50"]
    assert main(args) == 0
    assert main(args) == 0  # an agent folder is ours: replaced
    assert agents.load(out).kind == "raibert"
    project = _project(tmp_path)
    assert main(["train", "raibert", "--out", str(project), "--quiet", "--eval-pairs", "50",
                 "--force"]) == 0
    assert not (project / "paper.tex").exists()
    assert agents.load(project).kind == "raibert"


def test_save_refuses_a_folder_that_is_not_an_agent(tmp_path):
    from slip_gym.io import OutputNotOursError

    project = _project(tmp_path)
    agent = agents.make("raibert")
    with pytest.raises(OutputNotOursError, match=r"holds '\.git', a folder"):
        agent.save(project)
    _untouched(project)
    # an interrupted training leaves only its logs: that folder is ours
    (tmp_path / "run" / "tensorboard").mkdir(parents=True)
    agent.save(tmp_path / "run")
    assert (tmp_path / "run" / "tensorboard").is_dir()


def test_other_commands_refuse_foreign_outputs(tmp_path, capsys):
    project = _project(tmp_path)
    notes = tmp_path / "notes.npz"
    notes.write_bytes(b"not a dataset")
    cases = [
        (project, ["compare", "--config", "default", "--out", str(project), "--quiet"]),
        (project, ["scaling", "--out", str(project), "--quick", "--quiet"]),
        (project, ["plot", "return-map", "--out", str(project)]),
        (notes, ["generate-data", "--out", str(notes), "--quiet", "--n-valid", "10"]),
    ]
    for named, argv in cases:
        assert main(argv) == 2, argv
        assert str(named) in capsys.readouterr().err, argv
    _untouched(project)
    assert notes.read_bytes() == b"not a dataset"


def test_check_output_dir_rules(tmp_path):
    from slip_gym.io import OutputNotOursError, check_output_dir

    ours = ("agent.json", "model.zip", "tensorboard/")
    assert check_output_dir(tmp_path / "new", ours) == tmp_path / "new"
    (tmp_path / "empty").mkdir()
    check_output_dir(tmp_path / "empty", ours)
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "agent.json").write_text("{}")
    (tmp_path / "mine" / "model.zip").write_text("")
    (tmp_path / "mine" / "tensorboard").mkdir()
    check_output_dir(tmp_path / "mine", ours)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "agent.json").write_text("{}")
    (tmp_path / "other" / "data.csv").write_text("")
    with pytest.raises(OutputNotOursError, match=r"holds 'data\.csv', a file"):
        check_output_dir(tmp_path / "other", ours)
    check_output_dir(tmp_path / "other", ours, force=True)


def test_staged_dir_replaces_whole_or_not_at_all(tmp_path):
    from slip_gym.io import staged_dir

    out = tmp_path / "out"
    with staged_dir(out) as tmp:
        (tmp / "a.txt").write_text("1")
        (tmp / "records").mkdir()
        (tmp / "records" / "old.npz").write_text("")
    with staged_dir(out) as tmp:
        (tmp / "b.txt").write_text("2")
    assert sorted(p.name for p in out.iterdir()) == ["b.txt"]  # nothing stale
    with pytest.raises(RuntimeError), staged_dir(out) as tmp:
        (tmp / "c.txt").write_text("3")
        raise RuntimeError("interrupted")
    assert sorted(p.name for p in out.iterdir()) == ["b.txt"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]  # no temporaries left


def test_concurrent_writers_never_mix(tmp_path):
    """Many writers swapping folders into one output: it always holds one writer's set."""
    from slip_gym.io import staged_dir

    out = tmp_path / "out"
    errors = []

    def writer(k):
        try:
            for _ in range(15):
                with staged_dir(out) as tmp:
                    for name in ("summary.csv", "summary.md", f"only_{k}.txt"):
                        (tmp / name).write_text(str(k))
        except Exception as err:  # pragma: no cover - reported below
            errors.append(err)

    threads = [threading.Thread(target=writer, args=(k,)) for k in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    names = sorted(p.name for p in out.iterdir())
    assert len(names) == 3
    owner = (out / "summary.csv").read_text()
    assert (out / "summary.md").read_text() == owner and names[0] == f"only_{owner}.txt"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out"]


def test_replace_dir_onto_absent_target(tmp_path):
    from slip_gym.io import replace_dir

    new = tmp_path / "new"
    new.mkdir()
    (new / "x").write_text("1")
    replace_dir(new, tmp_path / "target")
    assert (tmp_path / "target" / "x").read_text() == "1" and not new.exists()
    np.testing.assert_equal(sorted(p.name for p in tmp_path.iterdir()), ["target"])
