# The two commands of the README: `make demo` and `make test`. Both build or
# refresh the virtual environment first, from PyPI (and Graphviz's dot from apt, for `rosco graph`).
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: venv demo test test-long bench clean lcmtypes

venv: $(STAMP)

$(STAMP): pyproject.toml
	command -v dot >/dev/null || (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq graphviz >/dev/null)  # rosco graph's dot
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]' --config-settings editable_mode=compat
	touch $(STAMP)

# make demo GUI=1: the same, in PyBullet's window.
demo: $(STAMP)
	$(BIN)/rosco demo $(if $(GUI),--gui)

# The layering first (import-linter names the import chain of a wrong arrow), then the tests.
# Serial on purpose: two simulator test files at once overload 2 cores (flaky timing).
test: $(STAMP)
	$(BIN)/lint-imports
	$(BIN)/python -m pytest -q -p no:xdist

test-long: $(STAMP)
	$(BIN)/python -m pytest -q -p no:xdist -m long

bench: $(STAMP)
	$(BIN)/rosco bench action-latency --json

clean:
	rm -rf $(VENV) build *.egg-info

# Regenerate the committed Python of lcmtypes/*.lcm (tests/test_lcmtypes.py checks it).
lcmtypes: $(STAMP)
	rm -f lcmtypes/__init__.py  # lcm-gen appends new types to an old one, out of order
	$(BIN)/lcm-gen -p --ppath . $$(ls lcmtypes/*.lcm | sort)
