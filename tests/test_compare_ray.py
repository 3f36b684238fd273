"""The default preset on a local Ray instance gives the process pool's summary.csv."""

import pytest

from slip_gym.compare import load_compare_config, run_compare


@pytest.mark.slow
def test_ray_backend_matches_process_pool(tmp_path):
    pytest.importorskip("ray", reason="the ray backend needs the optional extra: .[ray]")
    cfg = load_compare_config("default").replace(artifacts=str(tmp_path / "artifacts"),
                                                 tensorboard=False)
    pooled = run_compare(cfg.replace(backend="process"), tmp_path / "process", progress=False)
    ray_run = run_compare(cfg.replace(backend="ray"), tmp_path / "ray", progress=False)
    assert (ray_run.out / "summary.csv").read_bytes() == (pooled.out / "summary.csv").read_bytes()
