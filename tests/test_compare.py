"""End-to-end comparison on a tiny config: files, TensorBoard content, determinism."""

import csv
import math

import numpy as np
import pytest

from slip_gym.compare import SUMMARY_COLUMNS, AgentSpec, CompareConfig, run_compare
from slip_gym.compare.config import load_compare_config
from slip_gym.compare.evaluate import episode_plan
from slip_gym.config import load_slip_config


def tiny_config(tmp_path, **changes):
    cfg = CompareConfig(
        name="tiny",
        agents=(AgentSpec("deadbeat", "deadbeat"), AgentSpec("lookup_table", "lookup_table"),
                AgentSpec("raibert", "raibert")),
        seeds=2, episodes=5, strides=10, target_hold=4, backend="serial", workers=1,
        artifacts=str(tmp_path / "artifacts"), latency_queries=100, bootstrap_reps=200,
    )
    return cfg.replace(**changes)


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("compare")
    cfg = tiny_config(tmp)
    return cfg, run_compare(cfg, tmp / "out", progress=False), tmp


def test_results_folder(tiny_run):
    cfg, result, _ = tiny_run
    out = result.out
    for name in ("summary.csv", "paired.csv", "summary.md", "timing.csv", "config.yaml",
                 "versions.json"):
        assert (out / name).is_file(), name
    for plot in ("error_cdf", "speed_tracking", "latency", "accuracy_vs_stored_numbers",
                 "performance_profile"):
        assert (out / "plots" / f"{plot}.png").stat().st_size > 1000
    with open(out / "summary.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == SUMMARY_COLUMNS
    assert [r["agent"] for r in rows] == ["deadbeat", "lookup_table", "raibert"]
    for r in rows:
        assert int(r["strides"]) <= cfg.seeds * cfg.episodes * cfg.strides
        lo, mid, hi = (float(r[k]) for k in ("error_iqm_ci_low", "error_iqm", "error_iqm_ci_high"))
        assert lo <= mid <= hi
        assert int(r["train_seeds"]) == 1 and int(r["samples_per_stratum"]) == cfg.episodes
    deadbeat = rows[0]
    assert float(deadbeat["error_median"]) < 1e-4  # exact inverse where reachable
    md = (out / "summary.md").read_text()
    assert "| deadbeat |" in md
    assert "Ranking (nominal, by IQM" in md and "**deadbeat** > **lookup_table** (P = " in md


def test_paired_csv_matches_the_records(tiny_run):
    """paired.csv: every pair once, better-ranked first; P and the difference recomputed
    from the per-stride records; P(X, Y) = 1 - P(Y, X) by construction."""
    from slip_gym.compare.metrics import episode_scores
    from slip_gym.compare.runner import PAIRED_COLUMNS

    cfg, result, _ = tiny_run
    with open(result.out / "paired.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert tuple(rows[0]) == PAIRED_COLUMNS
    assert [(r["agent"], r["other"]) for r in rows] == [
        ("deadbeat", "lookup_table"), ("deadbeat", "raibert"), ("lookup_table", "raibert")]
    for r in rows:
        x = episode_scores(result.records[(r["agent"], "nominal")], cfg.episodes, cfg.strides)
        y = episode_scores(result.records[(r["other"], "nominal")], cfg.episodes, cfg.strides)
        wins, ties = int(np.sum(x < y)), int(np.sum(x == y))
        assert (int(r["wins"]), int(r["ties"])) == (wins, ties)
        assert float(r["probability_of_improvement"]) == pytest.approx(
            (wins + 0.5 * ties) / x.size)
        assert float(r["error_difference"]) == pytest.approx(float(np.mean(x - y)))
        lo, hi = float(r["probability_of_improvement_ci_low"]), float(
            r["probability_of_improvement_ci_high"])
        assert 0.0 <= lo <= float(r["probability_of_improvement"]) <= hi <= 1.0
    raibert = [r for r in rows if r["other"] == "raibert"]
    assert all(float(r["probability_of_improvement"]) == 1.0 for r in raibert)


def test_every_agent_runs_the_same_episodes_within_a_seed(tiny_run):
    """Within an evaluation seed every agent starts each episode at the same speed with
    the same target schedule; the seeds draw different episode lists."""
    cfg, result, _ = tiny_run
    for s in range(cfg.seeds):
        plans = []
        for a in cfg.agents:
            rec = result.records[(a.name, "nominal")][0][s]
            first = rec["stride"] == 0
            assert np.array_equal(rec["episode"][first], np.arange(cfg.episodes))
            plans.append((rec["apex_speed"][first], rec["target_speed"][rec["episode"] == 0]))
        for v0, targets in plans[1:]:
            assert np.array_equal(v0, plans[0][0])
            n = min(len(targets), len(plans[0][1]))
            assert np.array_equal(targets[:n], plans[0][1][:n])
    v0_seed0 = result.records[("deadbeat", "nominal")][0][0]["apex_speed"][:1]
    v0_seed1 = result.records[("deadbeat", "nominal")][0][1]["apex_speed"][:1]
    assert v0_seed0 != v0_seed1


def test_no_interval_from_fewer_than_five_samples_per_stratum(tmp_path):
    cfg = tiny_config(tmp_path, seeds=2, episodes=3, tensorboard=False)
    result = run_compare(cfg, tmp_path / "few", progress=False)
    for r in result.summary:
        assert r["samples_per_stratum"] == 3
        assert math.isnan(r["error_iqm_ci_low"]) and math.isnan(r["failures_per_100_ci_high"])
    assert all(math.isnan(p["probability_of_improvement_ci_low"]) for p in result.paired)
    md = (result.out / "summary.md").read_text()
    assert "(values: " in md and "too few samples for a CI" in md


def test_tensorboard_runs_tags_and_hparams(tiny_run):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    cfg, result, _ = tiny_run
    tb = result.out / "tensorboard"
    runs = sorted(p.name for p in tb.iterdir())
    expected = sorted(f"SlipReturnMap-v0__{a.name}__nominal" for a in cfg.agents)
    assert runs == expected  # one run per agent and variant, no stray extra runs
    for run in runs:
        ea = EventAccumulator(str(tb / run))
        ea.Reload()
        tags = set(ea.Tags()["scalars"])
        for tag in ("stride/tracking_error_pct", "stride/apex_speed_mps",
                    "stride/target_speed_mps", "episode/error_pct", "episode/failures"):
            assert tag in tags, (run, tag)
        # every error in percent, the unit in its tag, as summary.md shows them
        assert not any(t.endswith(("tracking_error", "episode_error", "error_iqm"))
                       for t in tags), sorted(tags)
        hp = ea.PluginTagToContent("hparams")
        assert sum(1 for k in hp if k.endswith("session_start_info")) == 1
        assert len(ea.Scalars("episode/error_pct")) == cfg.seeds * cfg.episodes
        row = next(r for r in result.summary if run.endswith(f"__{r['agent']}__nominal"))
        (iqm,) = ea.Scalars("final/error_iqm_pct")
        assert iqm.value == pytest.approx(100 * row["error_iqm"], rel=1e-6)
        (settled,) = ea.Scalars("final/settled_pct")
        assert settled.value == pytest.approx(100 * row["settled_fraction"], rel=1e-6)
        rec = result.records[(row["agent"], "nominal")][0][0]
        ok = rec["status"] == "ok"
        first = ea.Scalars("stride/tracking_error_pct")[0]
        assert first.value == pytest.approx(100 * rec["tracking_error"][ok][0], rel=1e-5)


def test_same_config_same_summary(tiny_run, tmp_path):
    cfg, result, _ = tiny_run
    again = run_compare(cfg.replace(tensorboard=False), tmp_path / "again", progress=False)
    assert (again.out / "summary.csv").read_bytes() == (result.out / "summary.csv").read_bytes()
    # and the cache was used
    assert all(t["cached"] for t in again.timing)


def test_process_pool_gives_same_summary(tiny_run, tmp_path):
    cfg, result, _ = tiny_run
    pooled = run_compare(cfg.replace(backend="process", workers=2, tensorboard=False),
                         tmp_path / "pooled", progress=False)
    assert (pooled.out / "summary.csv").read_bytes() == (result.out / "summary.csv").read_bytes()


def test_episode_plan_shared_and_held():
    cfg = CompareConfig(agents=(AgentSpec("d", "deadbeat"),), strides=12, target_hold=5)
    v0, sched = episode_plan(cfg, 2, 3)
    assert episode_plan(cfg, 2, 3) == (v0, sched)
    assert episode_plan(cfg, 2, 4) != (v0, sched)
    assert len(sched) == 12 and len(set(sched[:5])) == 1 and sched[5] != sched[4]
    assert all(cfg.target_band[0] <= t <= cfg.target_band[1] for t in sched)
    assert cfg.start_speed_range[0] <= v0 <= cfg.start_speed_range[1]


def test_presets_load_and_reject_unknown_keys(tmp_path):
    for name in ("default", "robustness"):
        cfg = load_compare_config(name)
        assert {a.kind for a in cfg.agents} == {"deadbeat", "lookup_table", "inverse_net",
                                                "ppo", "raibert"}
    default = load_compare_config("default")
    assert default.seeds >= 10 and default.episodes >= 20
    bad = tmp_path / "bad.yaml"
    bad.write_text("agents: {deadbeat: {}}\nseedz: 3\n")
    with pytest.raises(ValueError, match="seedz"):
        load_compare_config(bad)
    bad.write_text("agents: {deadbeat: {kindd: x}}\n")
    with pytest.raises(ValueError, match="kindd"):
        load_compare_config(bad)


def test_variant_scales_environment_only():
    from slip_gym import SlipParams
    from slip_gym.compare import VariantSpec

    p = SlipParams()
    heavy = VariantSpec("mass_x1.1", scale={"mass": 1.1}).apply(p)
    assert heavy.mass == pytest.approx(88.0) and heavy.energy == pytest.approx(1.1 * p.energy)
    assert heavy.apex_height(5.0) == pytest.approx(p.apex_height(5.0))
    with pytest.raises(ValueError, match="stiffnes"):
        VariantSpec("bad", scale={"stiffnes": 1.1})
    assert math.isclose(VariantSpec("n", obs_noise_std=0.1).obs_noise_std, 0.1)
    # only the scaled fields change; the parameters given stay as they were
    assert (heavy.stiffness, heavy.rest_length, heavy.gravity) == (
        p.stiffness, p.rest_length, p.gravity)
    assert p == SlipParams() and VariantSpec("n").apply(p) == p
    stiff = VariantSpec("k", scale={"stiffness": 1.5}).apply(p)
    assert stiff.stiffness == pytest.approx(30000.0) and stiff.energy == p.energy


def test_scaling_preset_loads():
    from slip_gym.compare.config import ScalingPreset, load_preset

    preset = load_preset("scaling")
    assert isinstance(preset, ScalingPreset) and preset.params == "human"
    assert isinstance(load_preset("default"), CompareConfig)


def test_a_saved_agent_directory_is_used_as_it_is(tmp_path):
    """``directory``: the same agent saved beforehand gives the same row as the built
    one; a wrong kind, other params or a config beside it are refused, and nothing
    there is deleted."""
    from slip_gym import agents
    from slip_gym.compare.runner import BuildJob, run_build_job

    saved = tmp_path / "saved_raibert"
    agents.make("raibert").save(saved)
    cfg = tiny_config(tmp_path, seeds=1, agents=(
        AgentSpec("raibert", "raibert"), AgentSpec("given", "raibert", directory=str(saved))))
    result = run_compare(cfg, tmp_path / "out", progress=False)
    rows = {r["agent"]: r for r in result.summary}
    skip = {"agent"}
    assert {k: v for k, v in rows["given"].items() if k not in skip} == \
        {k: v for k, v in rows["raibert"].items() if k not in skip}
    # nothing was built for "given"
    assert all(p.name.startswith("raibert-") for p in (tmp_path / "artifacts").iterdir())

    with pytest.raises(ValueError, match="kind 'deadbeat'"):
        run_build_job(BuildJob(AgentSpec("x", "deadbeat", directory=str(saved)), "human", {},
                               str(saved)))
    other = tmp_path / "other"
    agents.make("raibert", params=load_slip_config("human").params.replace(mass=75.0),
                angle_min_deg=62.0, angle_max_deg=74.0, speed_min=3.0, speed_max=5.2).save(other)
    with pytest.raises(agents.ParamsMismatchError):
        run_build_job(BuildJob(AgentSpec("y", "raibert", directory=str(other)), "human", {},
                               str(other)))
    assert (other / "agent.json").is_file() and (saved / "agent.json").is_file()
    with pytest.raises(ValueError, match="takes no config"):
        AgentSpec("z", "raibert", config="c.yaml", directory=str(saved))
    data = {"agents": {"g": {"kind": "raibert", "directory": str(saved)}}}
    from slip_gym.compare.config import _compare_from_data

    loaded = _compare_from_data(tmp_path / "c.yaml", data)
    assert loaded.agents[0].directory == str(saved)
    assert loaded.as_dict()["agents"]["g"]["directory"] == str(saved)


def test_saved_directories_are_one_agents_training_seeds(tmp_path):
    """``directories``: saved agents, one per training seed, give one row with
    ``train_seeds`` of them; seed 0's records are those of the first folder alone, the
    paired statistics pool them; both keys, a repeated folder or a config beside them
    are refused."""
    from slip_gym import agents
    from slip_gym.compare.config import _compare_from_data
    from slip_gym.compare.runner import train_seed_count

    first, second = tmp_path / "raibert_a", tmp_path / "raibert_b"
    agents.make("raibert").save(first)
    agents.make("raibert", gain=0.2).save(second)
    pooled = AgentSpec("pooled", "raibert", directories=(str(first), str(second)))
    cfg = tiny_config(tmp_path, seeds=1, tensorboard=False, agents=(
        AgentSpec("deadbeat", "deadbeat"), AgentSpec("one", "raibert", directory=str(first)),
        pooled))
    assert train_seed_count(pooled, cfg) == 2 and train_seed_count(cfg.agents[1], cfg) == 1
    result = run_compare(cfg, tmp_path / "out", progress=False)
    rows = {r["agent"]: r for r in result.summary}
    assert rows["pooled"]["train_seeds"] == 2 and rows["one"]["train_seeds"] == 1
    assert rows["pooled"]["samples_per_stratum"] == 2 * cfg.episodes
    pooled_records = result.records[("pooled", "nominal")]
    one = result.records[("one", "nominal")][0][0]
    assert len(pooled_records) == 2
    for key in ("angle", "tracking_error"):
        np.testing.assert_array_equal(pooled_records[0][0][key], one[key])
    assert not np.array_equal(pooled_records[1][0]["angle"], one["angle"])  # another gain
    pairs = {(p["agent"], p["other"]) for p in result.paired}
    assert {("deadbeat", "pooled"), ("deadbeat", "one")} <= pairs
    assert "pooled trained with 2 seeds" in (result.out / "summary.md").read_text()
    # the records read back as they were held; one training seed at a time
    # (tools/paired_by_train_seed.py): seed 0 of "pooled" is "one", whose P against
    # deadbeat is the complement of paired.csv's deadbeat-over-one
    from slip_gym.compare.runner import read_records

    back = read_records(result.out)
    assert set(back) == set(result.records)
    for key, per_train in result.records.items():
        for t, per_seed in enumerate(per_train):
            for s, rec in enumerate(per_seed):
                assert set(back[key][t][s]) == set(rec)
                for k, v in rec.items():
                    np.testing.assert_array_equal(back[key][t][s][k], v)
    import importlib.util
    from pathlib import Path

    spec = importlib.util.spec_from_file_location(
        "paired_by_train_seed", Path(__file__).resolve().parent.parent / "tools"
        / "paired_by_train_seed.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    rows = tool.per_train_seed(result.out, "pooled")
    assert [(r["train_seed"], r["other"]) for r in rows] == [
        (0, "deadbeat"), (0, "one"), (1, "deadbeat"), (1, "one")]
    by_pair = {(p["agent"], p["other"]): p for p in result.paired}
    assert rows[0]["probability_of_improvement"] == pytest.approx(
        1 - by_pair[("deadbeat", "one")]["probability_of_improvement"])
    assert rows[1]["probability_of_improvement"] == 0.5 and rows[1]["ties"] == cfg.episodes
    assert "| 1 | one |" in tool.markdown(rows, "pooled")
    with pytest.raises(ValueError, match="no agent 'nope'"):
        tool.per_train_seed(result.out, "nope")

    loaded = _compare_from_data(tmp_path / "c.yaml", {"agents": {"g": {
        "kind": "raibert", "directories": [str(first), str(second)]}}})
    assert loaded.agents[0].saved == (str(first), str(second))
    assert loaded.as_dict()["agents"]["g"]["directories"] == [str(first), str(second)]
    with pytest.raises(ValueError, match="not both"):
        AgentSpec("x", "raibert", directory=str(first), directories=(str(second),))
    with pytest.raises(ValueError, match="repeat"):
        AgentSpec("x", "raibert", directories=(str(first), str(first)))
    with pytest.raises(ValueError, match="'directories' takes no config"):
        AgentSpec("x", "raibert", config="c.yaml", directories=(str(first),))


def test_training_seeds_train_each_random_agent_several_times(tmp_path):
    """train_seeds 2: inverse_net trained with seeds 0 and 1 (two artifacts, different
    weights), deadbeat built once; each copy runs every evaluation seed's episodes."""
    from slip_gym.compare.runner import train_seed_count

    net = AgentSpec("inverse_net", "inverse_net", overrides={
        "max_epochs": 1, "hidden": [8], "dataset": {"n_valid": 4000, "workers": 1}})
    cfg = tiny_config(tmp_path, train_seeds=2, seeds=1, episodes=5, tensorboard=False,
                      agents=(AgentSpec("deadbeat", "deadbeat"), net))
    assert train_seed_count(cfg.agents[0], cfg) == 1 and train_seed_count(net, cfg) == 2
    result = run_compare(cfg, tmp_path / "out", progress=False)
    rows = {r["agent"]: r for r in result.summary}
    assert rows["inverse_net"]["train_seeds"] == 2 and rows["deadbeat"]["train_seeds"] == 1
    assert rows["inverse_net"]["samples_per_stratum"] == 2 * cfg.episodes
    assert len(result.records[("inverse_net", "nominal")]) == 2
    built = sorted(p.name for p in (tmp_path / "artifacts").iterdir()
                   if p.name.startswith("inverse_net-") and p.is_dir()
                   and not p.name.endswith(".training"))
    assert len(built) == 2
    from slip_gym import agents

    seeds = sorted(agents.load(tmp_path / "artifacts" / b).config.seed for b in built)
    assert seeds == [0, 1]
    a, b = (result.records[("inverse_net", "nominal")][t][0]["angle"] for t in range(2))
    assert not np.array_equal(a, b)  # two trainings, two policies
    with open(result.out / "summary.csv") as fh:
        assert "train_seeds" in next(csv.reader(fh))


def test_rerun_into_one_folder_leaves_nothing_stale(tmp_path):
    """A second run with fewer agents replaces the folder as a whole (no old records)."""
    first = tiny_config(tmp_path, seeds=1, episodes=1, strides=4, tensorboard=False)
    out = tmp_path / "out"
    run_compare(first, out, progress=False)
    assert len(list((out / "records").iterdir())) == 3
    second = first.replace(agents=(AgentSpec("raibert", "raibert"),))
    run_compare(second, out, progress=False)
    assert [p.name for p in (out / "records").iterdir()] == ["raibert__nominal.npz"]
    with open(out / "summary.csv") as fh:
        assert [r["agent"] for r in csv.DictReader(fh)] == ["raibert"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["artifacts", "out"]


def test_failed_run_keeps_the_old_results(tmp_path, monkeypatch):
    import slip_gym.compare.plots as compare_plots

    cfg = tiny_config(tmp_path, seeds=1, episodes=1, strides=4, tensorboard=False,
                      agents=(AgentSpec("raibert", "raibert"),))
    out = tmp_path / "out"
    run_compare(cfg, out, progress=False)
    before = (out / "summary.csv").read_bytes()

    def broken(*args, **kwargs):
        raise RuntimeError("interrupted")

    # a run of another config that fails after its tables are written
    monkeypatch.setattr(compare_plots, "plot_error_cdf", broken)
    with pytest.raises(RuntimeError):
        run_compare(cfg.replace(episodes=2), out, progress=False)
    assert (out / "summary.csv").read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["artifacts", "out"]
