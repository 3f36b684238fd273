"""What an output folder holds decides whether it is ours; an agent is the files its
``agent.json`` lists, so a file dropped beside them changes nothing."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from slip_gym import agents
from slip_gym.agents.base import METADATA_FILE, PAYLOAD_NAMES
from slip_gym.cli import main

DATA = Path(__file__).parent / "data"
#: Agents saved by format 2 (the digest over every file of the folder), kept as written.
FORMAT2 = {"lookup_table": DATA / "agent_format2_lookup_table",
           "raibert": DATA / "agent_format2_raibert"}
AgentFileError = getattr(agents, "AgentFileError", ValueError)


def _copy(src, dst):
    shutil.copytree(src, dst)
    return dst


@pytest.fixture(scope="module")
def table_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("folders") / "table"
    agents.make("lookup_table", n_speed=6, n_target=6).save(out)
    return out


def _answers(agent):
    v, t = np.linspace(3.5, 5.0, 5), np.linspace(5.0, 3.5, 5)
    return agent.touchdown_angle(v, t)


# -- an agent is what agent.json lists ----------------------------------------------------


def test_agent_json_lists_its_payload_files(table_dir):
    meta = json.loads((table_dir / METADATA_FILE).read_text())
    assert meta["format_version"] == 3 and meta["payload_files"] == ["table.npy"]


def test_extra_files_beside_an_agent_are_ignored(table_dir, tmp_path):
    d = _copy(table_dir, tmp_path / "agent")
    (d / ".DS_Store").write_bytes(b"\0\0\0\1Bud1")
    (d / "notes.txt").write_text("trained on Tuesday")
    (d / "extra").mkdir()
    (d / "extra" / "plot.png").write_bytes(b"png")
    assert np.array_equal(_answers(agents.load(d)), _answers(agents.load(table_dir)))


def test_a_listed_file_changed_or_missing_is_still_refused(table_dir, tmp_path):
    d = _copy(table_dir, tmp_path / "edited")
    table = np.load(d / "table.npy")
    np.save(d / "table.npy", table + 0.01)
    with pytest.raises(AgentFileError, match="digest mismatch"):
        agents.load(d)
    d = _copy(table_dir, tmp_path / "missing")
    (d / "table.npy").unlink()
    with pytest.raises(AgentFileError, match=r"payload file table\.npy listed in agent\.json is "
                                             r"missing"):
        agents.load(d)


@pytest.mark.parametrize("listed", [["../table.npy"], ["/etc/hostname"], ["table.npy",
                                                                          "table.npy"],
                                    "table.npy", [1]])
def test_a_listing_outside_the_folder_is_refused(table_dir, tmp_path, listed):
    from slip_gym.agents.base import DIGEST_KEY, payload_digest

    d = _copy(table_dir, tmp_path / "agent")
    meta = json.loads((d / METADATA_FILE).read_text())
    meta["payload_files"] = listed
    with pytest.raises(AgentFileError):
        meta[DIGEST_KEY] = payload_digest(d, meta)  # a tamperer cannot sign it either
    (d / METADATA_FILE).write_text(json.dumps(meta))
    with pytest.raises(AgentFileError, match=str(d)):
        agents.load(d)


@pytest.mark.parametrize("kind", sorted(FORMAT2))
def test_format_2_agents_load_as_before(kind, tmp_path):
    d = _copy(FORMAT2[kind], tmp_path / "agent")
    assert json.loads((d / METADATA_FILE).read_text())["format_version"] == 2
    agent = agents.load(d)
    assert agent.kind == kind
    fresh = agents.make(kind, **({"n_speed": 6, "n_target": 6} if kind == "lookup_table"
                                 else {}))
    assert np.allclose(_answers(agent), _answers(fresh), rtol=0, atol=1e-12)
    # a file added since: not part of the agent; named in a warning
    (d / "notes.txt").write_text("x")
    with pytest.warns(UserWarning, match=r"ignored notes\.txt"):
        agents.load(d)


def test_a_format_2_payload_edited_is_refused(tmp_path):
    d = _copy(FORMAT2["lookup_table"], tmp_path / "agent")
    np.save(d / "table.npy", np.load(d / "table.npy") + 0.01)
    (d / "notes.txt").write_text("x")
    with pytest.raises(AgentFileError, match="digest mismatch"):
        agents.load(d)


def test_every_agent_writes_only_known_payload_names(tmp_path):
    """:data:`PAYLOAD_NAMES` is what tells an old agent folder from someone's folder."""
    sizes = {"lookup_table": {"n_speed": 4, "n_target": 4}, "raibert_energy": {
        "slip": "g1_energy"}}
    for kind in ("deadbeat", "lookup_table", "raibert", "deadbeat_3d", "raibert_3d",
                 "raibert_energy"):
        d = agents.make(kind, **sizes.get(kind, {})).save(tmp_path / kind)
        meta = json.loads((d / METADATA_FILE).read_text())
        assert set(meta["payload_files"]) <= PAYLOAD_NAMES, kind
        assert {p.name for p in d.iterdir()} == {METADATA_FILE, *meta["payload_files"]}


# -- a folder is ours only when all of it is --------------------------------------------


def test_train_refuses_a_folder_with_one_right_name_among_others(tmp_path, capsys):
    p = tmp_path / "p"
    (p / "src").mkdir(parents=True)
    (p / "agent.json").write_text("{}")
    (p / "notes.txt").write_text("notes")
    assert main(["train", "deadbeat", "--out", str(p), "--quiet", "--eval-pairs", "20"]) == 2
    err = capsys.readouterr().err
    assert "'notes.txt'" in err and "--force" in err
    assert sorted(x.name for x in p.iterdir()) == ["agent.json", "notes.txt", "src"]
    assert main(["train", "deadbeat", "--out", str(p), "--quiet", "--eval-pairs", "20",
                 "--force"]) == 0
    assert agents.load(p).kind == "deadbeat" and not (p / "notes.txt").exists()


def test_an_agent_folder_with_a_note_is_not_replaced(table_dir, tmp_path, capsys):
    d = _copy(table_dir, tmp_path / "agent")
    (d / "notes.txt").write_text("mine")
    assert main(["train", "raibert", "--out", str(d), "--quiet", "--eval-pairs", "20"]) == 2
    assert "'notes.txt'" in capsys.readouterr().err
    assert (d / "notes.txt").read_text() == "mine"


@pytest.mark.parametrize("kind", sorted(FORMAT2))
def test_an_old_agent_folder_is_still_ours(kind, tmp_path):
    d = _copy(FORMAT2[kind], tmp_path / "agent")
    (d / "tensorboard").mkdir()  # the logs of a training, as train writes them
    assert main(["train", "raibert", "--out", str(d), "--quiet", "--eval-pairs", "20"]) == 0
    assert agents.load(d).kind == "raibert"


def test_compare_refuses_results_beside_someones_thesis(tmp_path, capsys):
    out = tmp_path / "out"
    (out / "raw").mkdir(parents=True)
    (out / "summary.csv").write_text("agent\n")
    (out / "thesis.tex").write_text("\\chapter{Results}\n")
    config = tmp_path / "c.yaml"
    config.write_text("agents: {deadbeat: {}}\nseeds: 1\nepisodes: 1\nstrides: 2\n"
                      f"backend: serial\nartifacts: {tmp_path / 'artifacts'}\n")
    assert main(["compare", "--config", str(config), "--out", str(out), "--quiet"]) == 2
    assert "'raw', a folder" in capsys.readouterr().err  # the first foreign entry
    assert (out / "thesis.tex").is_file() and (out / "raw").is_dir()


def test_scaling_refuses_a_folder_with_its_marker_among_others(tmp_path, capsys):
    out = tmp_path / "out"
    out.mkdir()
    (out / "scaling.json").write_text("{}")
    (out / "draft.md").write_text("keep")
    assert main(["scaling", "--out", str(out), "--quick", "--quiet"]) == 2
    assert "'draft.md'" in capsys.readouterr().err
    assert (out / "draft.md").read_text() == "keep"


def test_a_results_name_in_the_wrong_form_is_foreign(tmp_path):
    from slip_gym.compare.runner import RESULTS_ENTRIES
    from slip_gym.io import OutputNotOursError, check_output_dir

    out = tmp_path / "out"
    (out / "summary.csv").mkdir(parents=True)  # a folder where a file belongs
    with pytest.raises(OutputNotOursError, match=r"'summary\.csv', a folder"):
        check_output_dir(out, RESULTS_ENTRIES)
    shutil.rmtree(out / "summary.csv")
    (out / "records").symlink_to(tmp_path)  # a link is never ours
    with pytest.raises(OutputNotOursError, match="'records'"):
        check_output_dir(out, RESULTS_ENTRIES)
