# Two commands for a fresh machine: `make demo` (the main job) and `make test` (every check CI runs).
# Both create .venv if missing, install what they need through uv's shared cache, and build the
# extension in release mode; a second run reuses all of it.

VENV ?= .venv
PY := $(VENV)/bin/python
UV := $(VENV)/bin/uv
STAMP := $(VENV)/.searoom-deps
export UV_LINK_MODE ?= hardlink
export VIRTUAL_ENV := $(abspath $(VENV))
# One interpreter for every cargo invocation, so pyo3 is not rebuilt between them.
export PYO3_PYTHON := $(abspath $(PY))

.PHONY: all demo test build deps rust-check py-check wheel-check rllib-install rllib-check bench bench-env bench-render bench-vector bench-rllib soak fmt clean

all: test

$(PY):
	python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --disable-pip-version-check uv

$(STAMP): pyproject.toml | $(PY)
	$(UV) pip install --quiet --python $(PY) -r pyproject.toml --extra test --extra train --extra render
	touch $@

deps: $(STAMP)

# With the test hooks (cargo feature fault-injection). The module is an abi3 one
# (_native.abi3.so); a version-tagged one left by an older build would shadow it.
build: deps
	rm -f python/searoom/_native.cpython-*.so
	$(VENV)/bin/maturin develop --release --uv --quiet --features fault-injection

demo: build
	$(PY) training/demo.py --out demo-out

rust-check: deps
	cargo fmt --all -- --check
	cargo clippy --workspace --all-targets -- -D warnings
	cargo test --workspace

py-check: build
	$(VENV)/bin/ruff check python training tests benchmarks
	$(VENV)/bin/ruff format --check python training tests benchmarks
	$(VENV)/bin/pytest -q

# The published wheel: built without the test hooks into a temporary folder, installed into a
# throwaway venv there (gymnasium and numpy through uv's shared cache), one step of an
# environment from outside the source tree, and no test hook in it. The folder is removed
# whatever happens.
wheel-check: deps
	@tmp=$$(mktemp -d "$${TMPDIR:-/tmp}/searoom-wheel.XXXXXX") && trap 'rm -rf "$$tmp"' EXIT && \
	$(VENV)/bin/maturin build --release --quiet --out "$$tmp/dist" && \
	$(UV) venv --quiet --python $(PY) "$$tmp/venv" && \
	$(UV) pip install --quiet --python "$$tmp/venv/bin/python" "$$tmp"/dist/*.whl && \
	cd "$$tmp" && "$$tmp/venv/bin/python" -c "$$WHEEL_CHECK" && \
	echo "wheel-check: $$(basename "$$tmp"/dist/*.whl) installs and steps, without test hooks"

define WHEEL_CHECK
import gymnasium as gym
import searoom
import searoom._native as native

assert "site-packages" in searoom.__file__, searoom.__file__
env = gym.make("searoom/HeadOn-v0")
env.reset(seed=0)
env.step(env.action_space.sample())
hooks = [h for h in ("_panic_for_tests",) if hasattr(native, h)]
hooks += [h for h in ("_inject_panic", "_bench_steps") if hasattr(native.Batch, h)]
assert not hooks, f"test hooks in the published wheel: {hooks}"
endef
export WHEEL_CHECK

# Ray RLlib and Tune (the rllib extra) in a venv of their own, .venv-rllib: ray[rllib] pins
# gymnasium exactly (1.2.2 in Ray 2.61), older than the one .venv has. searoom goes in as the
# wheel wheel-check builds (cargo reuses that build), and tests/rllib runs there with the
# gymnasium-facing tests of the environment under that gymnasium.
RLLIB_VENV := .venv-rllib
RLLIB_PY := $(RLLIB_VENV)/bin/python
RLLIB_STAMP := $(RLLIB_VENV)/.searoom-deps

$(RLLIB_STAMP): pyproject.toml | $(PY)
	$(UV) venv --quiet --allow-existing --python $(PY) $(RLLIB_VENV)
	$(UV) pip install --quiet --python $(RLLIB_PY) -r pyproject.toml --extra rllib --extra test
	touch $@

rllib-install: deps $(RLLIB_STAMP)
	@tmp=$$(mktemp -d "$${TMPDIR:-/tmp}/searoom-rllib.XXXXXX") && trap 'rm -rf "$$tmp"' EXIT && \
	$(VENV)/bin/maturin build --release --quiet --out "$$tmp/dist" && \
	$(UV) pip install --quiet --python $(RLLIB_PY) --no-deps --reinstall-package searoom \
		"$$tmp"/dist/*.whl

rllib-check: rllib-install
	VIRTUAL_ENV=$(abspath $(RLLIB_VENV)) $(RLLIB_PY) -m pytest -q -p no:cacheprovider \
		tests/rllib tests/test_env.py tests/test_contract.py

test: rust-check py-check wheel-check rllib-check

bench: build
	cargo bench -p searoom-geometry

bench-env: build
	$(PY) benchmarks/bench_env.py --steps 50000

bench-vector: build
	$(PY) benchmarks/bench_vector.py --seconds 1

bench-rllib: rllib-install
	$(RLLIB_PY) benchmarks/bench_rllib.py --num-envs 16 --steps 8192 --repeats 5

bench-render: build
	taskset -c 1 $(PY) benchmarks/bench_render.py --frames 2000

# The shield's soak (docs/safety.md): SOAK_EPISODES seeded random-policy episodes per family
# and shield through the native batch, with 95 % Wilson intervals. A script, never a test.
SOAK_EPISODES ?= 100000
SOAK_ARGS ?=
soak:
	cargo run --release -p searoom-sim --example soak -- $(SOAK_EPISODES) $(SOAK_ARGS)

fmt: deps
	cargo fmt --all
	$(VENV)/bin/ruff check --fix python training tests benchmarks
	$(VENV)/bin/ruff format python training tests benchmarks

clean:
	cargo clean
	rm -rf $(VENV) $(RLLIB_VENV)
