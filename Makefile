# Two commands do everything on a fresh Debian 12 machine: `make demo` and `make test`.
# Each step is skipped when its inputs have not changed (stamps in .stamps/).
SHELL := /bin/bash
.SHELLFLAGS := -eo pipefail -c
ROOT := $(CURDIR)
VENV := $(ROOT)/.venv
WS := $(ROOT)/.ws
STAMPS := $(ROOT)/.stamps
# /usr/bin first: the pyenv python3 cannot see Debian's ROS packages.
export PATH := $(VENV)/bin:/usr/bin:/bin:$(PATH)
RUN := source $(ROOT)/tools/env.sh &&
PKG_SOURCES := CMakeLists.txt package.xml setup.py $(wildcard msg/*.msg srv/*.srv action/*.action)
# Interface-only packages (interfaces/<pkg>/) built beside ours when the system lacks them;
# every file under interfaces/ is a prerequisite of the workspace.
IFACE_SOURCES := $(shell find interfaces -type f 2>/dev/null)
# The workspace sees the package through per-item links: linking the repository root itself
# would put .ws inside its own source space (a loop rospack and rosrun walk forever).
PKG_ITEMS := CMakeLists.txt package.xml setup.py msg srv action src scripts launch config test bench docs

.PHONY: help setup apt demo test unit rostest bench lint clean FORCE
help:
	@echo "make demo   - set up (apt, venv, catkin workspace), start the cell, run the main job"
	@echo "make test   - set up, then pytest unit tests and rostest integration tests"
	@echo "make bench  - set up plus comparators, then run bench/*.py"
	@echo "make lint   - ruff"

apt:
	@bash tools/install_apt.sh config/apt-packages.txt

$(STAMPS)/venv: requirements.txt requirements-nodeps.txt | apt
	@mkdir -p $(STAMPS)
	@[ -x $(VENV)/bin/python ] || /usr/bin/python3 -m venv --system-site-packages $(VENV)
	$(VENV)/bin/python -m pip install -q --disable-pip-version-check -r requirements.txt
	$(VENV)/bin/python -m pip install -q --disable-pip-version-check --no-deps -r requirements-nodeps.txt
	@touch $@

$(STAMPS)/bench-deps: requirements-bench.txt $(STAMPS)/venv
	$(VENV)/bin/python -m pip install -q --disable-pip-version-check -r requirements-bench.txt
	@touch $@

# Which interface packages the system lacks (tools/interface_packages.sh), checked on every run;
# the file changes only when the answer does. A package dropped from the list (the system now
# has it) takes the build and devel spaces with it: its stale generated modules would shadow
# the system's.
$(STAMPS)/interfaces: FORCE
	@mkdir -p $(STAMPS)
	@bash tools/interface_packages.sh > $@.new
	@if ! cmp -s $@.new $@; then \
	  if [ -f $@ ] && [ -n "$$(comm -23 <(sort $@) <(sort $@.new))" ]; then rm -rf $(WS)/build $(WS)/devel; fi; \
	  mv $@.new $@; \
	else rm -f $@.new; fi
FORCE:

$(STAMPS)/workspace: $(PKG_SOURCES) $(IFACE_SOURCES) $(STAMPS)/interfaces $(STAMPS)/venv
	@rm -f $(WS)/src/manipulation_framework 2>/dev/null || true
	@mkdir -p $(WS)/src/manipulation_framework
	@for item in $(PKG_ITEMS); do ln -sfn $(ROOT)/$$item $(WS)/src/manipulation_framework/$$item; done
	@for link in $(WS)/src/*; do \
	  if [ -L "$$link" ] && [[ "$$(readlink "$$link")" == $(ROOT)/interfaces/* ]]; then rm -f "$$link"; fi; \
	done
	@for pkg in $$(cat $(STAMPS)/interfaces); do ln -sfn $(ROOT)/interfaces/$$pkg $(WS)/src/$$pkg; done
	cd $(WS) && catkin_make -DPYTHON_EXECUTABLE=$(VENV)/bin/python3 -DCATKIN_ENABLE_TESTING=OFF \
	  -DCMAKE_BUILD_TYPE=Release > $(WS)/build.log 2>&1 || { tail -n 40 $(WS)/build.log; exit 1; }
	@touch $@

setup: apt $(STAMPS)/workspace

demo: setup
	$(RUN) python scripts/run_demo

test: setup
	$(RUN) bash tools/run_tests.sh

unit: setup
	$(RUN) python -m pytest -q test/unit

rostest: setup
	$(RUN) bash tools/run_tests.sh --rostest-only

bench: setup $(STAMPS)/bench-deps
	$(RUN) bash tools/fetch_mbm.sh
	$(RUN) python bench/ik_bench.py
	$(RUN) python bench/collision_bench.py
	$(RUN) python bench/mbm_bench.py
	$(RUN) python bench/locations_bench.py
	$(RUN) python bench/execution_bench.py
	$(RUN) python bench/concurrent_plans.py
	$(RUN) python bench/pick_bench.py
	$(RUN) python bench/pipeline_bench.py

lint: setup
	$(RUN) ruff check src scripts bench test tools

clean:
	rm -rf $(WS) $(STAMPS) .pytest_cache
