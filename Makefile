# Two commands set everything up on a fresh machine and run: `make demo` and `make test`.
PYTHON ?= python3.11
VENV ?= .venv
PACKAGES := iapf_common iapf_planner sim_world uwb_lidar_sim hybrid_leg_kinematics iapf_bringup
BIN := $(VENV)/bin
STAMP := $(VENV)/.iapf-installed
export AMENT_PREFIX_PATH := $(abspath $(VENV))
export PYTHONDONTWRITEBYTECODE := 1

.PHONY: setup demo test test-unit test-node test-integration evaluate benchmark colcon-build clean

setup: $(STAMP)

$(STAMP): requirements.txt $(foreach p,$(PACKAGES),src/$(p)/setup.py src/$(p)/package.xml)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -r requirements.txt
	$(BIN)/python -m pip install --quiet --no-deps $(foreach p,$(PACKAGES),-e src/$(p))
	$(BIN)/python -m iapf_bringup.precompile
	touch $@

demo: setup
	$(BIN)/python -m iapf_bringup.demo

test: setup
	$(BIN)/python -m pytest tests

test-unit: setup
	$(BIN)/python -m pytest tests/unit

test-node: setup
	$(BIN)/python -m pytest tests/node

test-integration: setup
	$(BIN)/python -m pytest tests/integration

evaluate: setup
	$(BIN)/python -m iapf_bringup.evaluation.evaluate

benchmark: setup
	$(BIN)/python benchmarks/run_all.py

colcon-build: setup
	$(BIN)/colcon build --base-paths src --build-base build --install-base install

clean:
	rm -rf build install log .pytest_cache
