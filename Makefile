# Each target does its own set-up (scripts/setup.sh is idempotent), so on a fresh machine
# `make collect` and `make test` are all you need.
export MUJOCO_GL ?= egl

.PHONY: setup collect test lint bench il
setup:
	@bash scripts/setup.sh

# A second `make collect` appends to the same dataset instead of refusing an existing root.
DEFAULT_DATASET := datasets/oat_stack_ur5e_2f85
collect: setup  ## the main job: record stack demonstrations (synthetic operator when no webcam)
	uv run collect --task stack $(if $(wildcard $(DEFAULT_DATASET)),--resume) $(ARGS)

test: setup  ## the test suite (2 workers)
	uv run pytest -n 2 --dist loadgroup -q $(ARGS)

lint: setup
	uv run ruff check . && uv run ruff format --check .

bench: setup  ## regenerate benchmarks/README.md
	uv run python -m benchmarks.report

# One imitation-learning run (benchmarks/il/run.py): record DEMOS demos with collect, train with
# lerobot-train, evaluate with lerobot-eval on held-out seeds, write benchmarks/results/il/*.json.
TASK ?= stack
DEMOS ?= 50
il: setup  ## record -> lerobot-train -> lerobot-eval (e.g. make il TASK=stack DEMOS=50 ARGS="--steps 4000")
	uv run python -m benchmarks.il.run --task $(TASK) --demos $(DEMOS) $(ARGS)
