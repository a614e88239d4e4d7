# One-line targets over a virtual environment that the first call creates.
VENV := .venv
PY := $(VENV)/bin/python
READY := $(VENV)/.ready

.PHONY: run test check bench chart clean

run: $(READY) ; $(PY) -m glintview start
test: $(READY) ; $(PY) -m pytest -q
check: $(READY) ; $(PY) -m glintview check
bench: $(READY) ; $(PY) -m glintview bench $(BENCH_ARGS)
chart: $(READY) ; $(PY) -m glintview study -o docs/study
clean: ; rm -rf $(VENV) out build dist

$(READY): pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	touch $(READY)
