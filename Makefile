# tactex: `make demo` explores the default object, `make test` runs the test suite. Both bootstrap first.
VENV := .venv
PY := $(VENV)/bin/python
export AMENT_PREFIX_PATH := $(CURDIR)/$(VENV)
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST

.PHONY: setup demo test test-all bench clean

setup:
	@scripts/setup.sh

demo: setup
	$(VENV)/bin/tactex explore

# Fast default suite (unit tests and a short multi-process graph run); `make test-all` adds the slow
# end-to-end acceptance runs.
test: setup
	$(PY) -m pytest -m "not slow"

test-all: setup
	$(PY) -m pytest

# Benchmarks (minutes to an hour): results as JSON, markdown and PNG in bench/results.
bench: setup
	$(VENV)/bin/tactex bench exploration

clean:
	rm -rf build $(VENV)
