PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
BIN := $(VENV)/bin

.PHONY: demo test

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip

demo: $(BIN)/python
	$(BIN)/python -m pip install -q -e .
	@mkdir -p demo
	@# check: exit 3 (infeasible) and 4 (confirmed counterexample) are findings
	$(BIN)/swarmlink check examples/fig7.json --simulate --plot demo/fig7_check.png || test $$? -eq 3 -o $$? -eq 4
	@# exit status 3 is a finding (an outcome other than success), not an error
	$(BIN)/swarmlink simulate examples/fig7.json --plot demo/fig7.png --animate demo/fig7.gif --out demo/fig7.npz || test $$? -eq 3
	@echo "demo: wrote demo/fig7_check.png (feasibility report), demo/fig7.png (trajectories), demo/fig7.gif (animation), demo/fig7.npz (the run)"

test: $(BIN)/python
	$(BIN)/python -m pip install -q -e '.[test,dask]'
	$(BIN)/python -m pytest -q
