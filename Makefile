# The two commands of the README: `make demo` and `make test`. Both build or
# refresh the virtual environment first, from PyPI only.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
GUI    ?= 0

.PHONY: venv demo test test-long bench clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/rosco demo $(if $(filter 1,$(GUI)),--gui,)

test: $(STAMP)
	$(BIN)/python -m pytest -n 2 -q

test-long: $(STAMP)
	$(BIN)/python -m pytest -n 2 -q -m long

bench: $(STAMP)
	$(BIN)/rosco bench action-latency --json

clean:
	rm -rf $(VENV) build *.egg-info
