# slip_gym: the same commands locally and in CI.
#   make compare   set up .venv, then run the main job (the agent comparison)
#   make test      set up .venv, then run the default test suite (lint included)
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
export MUJOCO_GL ?= egl
export MPLBACKEND ?= Agg

.PHONY: setup test test-slow lint compare bench plots clean system-deps

setup: $(STAMP)

# torch: the CPU build 2.13.0 is tried first (some machines keep it on disk); any
# release >= 2.8 satisfies the project, so nothing else forces a multi-GB CUDA download.
$(STAMP): pyproject.toml
	$(MAKE) --no-print-directory system-deps
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet "torch==2.13.0" || $(BIN)/python -m pip install --quiet "torch>=2.8"
	$(BIN)/python -m pip install --quiet -e ".[dev,video]"
	touch $(STAMP)

# Mesa's EGL for MuJoCo's offscreen renderer on the CPU; installed only when missing.
system-deps:
	@if ! ldconfig -p 2>/dev/null | grep -q 'libEGL.so.1'; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq \
	      libegl1 libegl-mesa0 libgl1-mesa-dri libgles2 >/dev/null; \
	  else echo "warning: libEGL missing; MuJoCo rendering (MUJOCO_GL=egl) will fail"; fi; \
	fi

lint: $(STAMP)
	$(BIN)/ruff check .

test: $(STAMP) lint
	$(BIN)/python -m pytest

# The slow tests (training to the targets, Ray, RL Zoo, TensorBoard over HTTP, the
# humanoid, the wheel installed in a fresh venv).
test-slow: $(STAMP)
	$(BIN)/python -m pip install --quiet -e ".[ray,zoo]"
	$(BIN)/python -m pytest -m slow

compare: $(STAMP)
	$(BIN)/slip-gym compare --config configs/compare/default.yaml --out results/compare

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_return_map.py
	$(BIN)/python benchmarks/bench_return_map_3d.py
	$(BIN)/python benchmarks/bench_env.py
	$(BIN)/python benchmarks/bench_dataset.py
	$(BIN)/python benchmarks/bench_mlp.py
	$(BIN)/slip-gym train ppo --out artifacts/bench-ppo --quiet
	$(BIN)/python benchmarks/bench_agents.py --ppo artifacts/bench-ppo
	$(BIN)/slip-gym train ppo_3d --out artifacts/bench-ppo3d --quiet
	$(BIN)/python benchmarks/bench_agents_3d.py --ppo artifacts/bench-ppo3d
	# the G1 steering set's agents (configs/slip/g1_steer.yaml names their configs)
	for a in inverse_net_3d ppo_3d; do \
	  $(BIN)/slip-gym train $$a --params g1_steer --out artifacts/g1_steer/$$a --quiet || exit 1; done
	$(BIN)/python benchmarks/bench_agents_3d.py --params g1_steer \
	  --net artifacts/g1_steer/inverse_net_3d --ppo artifacts/g1_steer/ppo_3d
	taskset -c 0 $(BIN)/python benchmarks/bench_humanoid.py
	for a in deadbeat lookup_table raibert inverse_net ppo; do \
	  $(BIN)/slip-gym train $$a --params g1 --config configs/agents/$${a}_g1.yaml \
	    --out artifacts/g1/$$a --quiet || exit 1; done
	# PPO fine-tuned on the robot from the template PPO above (about 18 min on one core)
	taskset -c 0 $(BIN)/slip-gym train ppo --params g1 --config configs/agents/ppo_g1_robot.yaml \
	  --init artifacts/g1/ppo --out artifacts/g1/ppo_robot --quiet
	taskset -c 0 $(BIN)/python benchmarks/bench_humanoid_run.py --agents-dir artifacts/g1
	# HumanoidRun-v1's agents are built for its own SLIP set (configs/slip/g1_v1.yaml)
	for a in deadbeat lookup_table raibert inverse_net ppo; do \
	  $(BIN)/slip-gym train $$a --params g1_v1 --config configs/agents/$${a}_g1.yaml \
	    --out artifacts/g1_v1/$$a --quiet || exit 1; done
	$(BIN)/python benchmarks/bench_humanoid_robust.py --agents-dir artifacts/g1_v1 --workers 2
	taskset -c 0 $(BIN)/python benchmarks/bench_humanoid_momentum.py
	taskset -c 0 $(BIN)/python benchmarks/bench_humanoid_span.py --conservative
	# HumanoidRun-v2's agents are built for its own SLIP set (configs/slip/g1_v2.yaml)
	for a in inverse_net_energy ppo_energy; do \
	  $(BIN)/slip-gym train $$a --params g1_v2 --config configs/agents/$$a.yaml \
	    --out artifacts/g1_v2/$$a --quiet || exit 1; done
	$(BIN)/python benchmarks/bench_humanoid_span.py --agents-dir artifacts/g1_v2 --workers 2 \
	  --stretch 2.0 --seed0 100

plots: $(STAMP)
	$(BIN)/slip-gym plot return-map --out docs/img
	$(BIN)/slip-gym plot return-map-3d --out docs/img
	$(BIN)/python benchmarks/bench_humanoid.py --plots docs/img

clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache
