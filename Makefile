# One-line targets over a virtual environment that the first call creates.
VENV := .venv
PY := $(VENV)/bin/python
READY := $(VENV)/.ready

.PHONY: run test check bench chart docs scene-reference demo soak mutate clean

run: $(READY) ; $(PY) -m glintview start
test: $(READY) ; $(PY) -m pytest -q
check: $(READY) ; $(PY) -m glintview check
bench: $(READY) ; $(PY) -m glintview bench $(BENCH_ARGS)
# the full study into out/study (yours to look at; nothing committed changes)
chart: $(READY) ; $(PY) -m glintview study -o out/study
# the project's own: regenerate the committed figures in docs/study, and docs/scene-reference.md
docs: scene-reference ; $(PY) -m glintview study -o docs/study
# docs/scene-reference.md from the declarations and the committed method files (tests/test_docs.py checks it)
scene-reference: $(READY)
	$(PY) -m glintview scene-reference -o docs/scene-reference.md \
	  $(foreach m,$(basename $(notdir $(shell git ls-files 'shaders/glints/*.glsl'))),--method $(m))
# the default animation ([animation] table) of every shipped scene, as out/SCENE.mp4
demo: $(READY)
	mkdir -p out
	$(foreach s,$(basename $(notdir $(wildcard scenes/*.toml))),$(PY) -m glintview animate $(s) -o out/$(s).mp4 &&) true
# issue 14's long reliability runs (parameter fuzz, kills during writes, hot-reload and viewer soaks under Xvfb):
# about 45 minutes on llvmpipe, 2 cores (the viewer run is 20 minutes by time); writes docs/reliability.md
soak: $(READY) ; $(PY) -m glintview.soak -o docs/reliability.md $(SOAK_ARGS)
# issue 14's mutation test: one-line mutants of the committed tree (HEAD) in a scratch copy, each against its tests;
# the kill rate and every survivor into docs/reliability.md (its own section); minutes on 2 cores
mutate: $(READY) ; $(PY) -m glintview.soak.mutate -o docs/reliability.md $(MUTATE_ARGS)
clean: ; rm -rf $(VENV) out build dist

$(READY): pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[dev]'
	touch $(READY)
