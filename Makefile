# rovnav: `make up` runs the whole system on the simulator, `make test` runs every test,
# `make lint` and `make typecheck` check the code (settings in pyproject.toml).
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
PACKAGES := libs/rovnav services/sim services/gateway services/estimator services/pilot \
            services/video services/console services/recorder services/launcher services/dvl \
            services/usbl services/mavlink services/tracker services/foxglove lab
STAMP  := $(VENV)/.bootstrapped
SRC_DIRS := $(wildcard libs/*/src services/*/src lab/src)
PYPROJECTS := $(addsuffix /pyproject.toml,$(PACKAGES)) requirements-dev.txt

.PHONY: bootstrap up test test-fast lint typecheck bench bench-nav faults firmware firmware-budget clean

bootstrap: $(STAMP)

$(STAMP): $(PYPROJECTS)
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet $(addprefix -e ,$(PACKAGES)) -r requirements-dev.txt
# MAVProxy, the independent ground station of the MAVLink tests, runs on pymavlink and
# pyserial; its declared opencv-python (not headless: it shares cv2 with the video
# service's opencv-python-headless) and vtk serve map and GUI modules the tests never load.
	$(BIN)/python -m pip install --quiet --no-deps "MAVProxy>=1.8"
	touch $@

up: bootstrap
	$(BIN)/rovnav up

test: bootstrap
	$(BIN)/python -m pytest

test-fast: bootstrap
	$(BIN)/python -m pytest -m "not slow"

lint: bootstrap
	$(BIN)/ruff check .

typecheck: bootstrap
	MYPYPATH=$(subst $(eval) ,:,$(SRC_DIRS)) $(BIN)/mypy

bench: bootstrap
	$(BIN)/python -m rovnav_lab.bench

# Navigation benchmarks (BROAD: thesis filter vs ESKF vs VQF; Monte-Carlo thesis vs new with the
# verdict on the defaults), one table per function.
# e.g. make bench-nav BENCH_NAV_ARGS="--table montecarlo --seeds 2 --duration 300"
BENCH_NAV_ARGS ?=
bench-nav: bootstrap
	$(BIN)/python -m rovnav_lab.bench_nav $(BENCH_NAV_ARGS)

# The fault table (kills, freezes, garbage, silence, rogue client, starvation, fuzzing, soak):
# e.g. make faults FAULTS_ARGS="--rows kill,stop --soak-s 120"
FAULTS_ARGS ?=
faults: bootstrap
	$(BIN)/python -m rovnav_lab.faults $(FAULTS_ARGS)

firmware:
	$(MAKE) -C firmware

firmware-budget:
	$(MAKE) -C firmware budget

clean:
	rm -rf $(VENV) .pytest_cache .mypy_cache .ruff_cache
