# Copyright 2026 The auv_attitude authors
# SPDX-License-Identifier: Apache-2.0
#
# make run   - the main job (installs what it needs on first use)
# make test  - every test: colcon build + colcon test (unit, node, pipeline, lint), on three
#              pytest-xdist workers (most tests wait on node processes), one ROS domain each

VENV := .venv
PY := $(VENV)/bin/python
COLCON := $(VENV)/bin/colcon
COLCON_DIRS := --build-base build --install-base install
export PATH := $(CURDIR)/$(VENV)/bin:$(PATH)

.PHONY: venv run test build montecarlo clean

venv:
	@bash tools/setup_env.sh
	@$(PY) -m auv_attitude.core

run: venv
	@$(PY) -m auv_attitude.cli run

montecarlo: venv
	@$(PY) -m auv_attitude.cli montecarlo --runs 500 --seed 1 --plots runs/mc500 --json runs/mc500.json --force

build: venv
	@$(COLCON) --log-base log build --base-paths . $(COLCON_DIRS) \
	  --event-handlers console_cohesion- summary+

test: build
	@$(COLCON) --log-base log test --base-paths . $(COLCON_DIRS) \
	  --event-handlers console_direct+ summary+ --return-code-on-test-failure \
	  --pytest-args -ra --durations=10 -n 3 --dist loadfile; rc=$$?; \
	$(COLCON) test-result --test-result-base build --verbose; exit $$rc

clean:
	rm -rf build install log
