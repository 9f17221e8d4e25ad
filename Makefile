# The two commands of the README: `make demo` runs the main job, `make test` runs the suite.
PY ?= python3.11
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test install proto proto-check bench clean

$(STAMP): pyproject.toml
	@command -v $(PY) >/dev/null || { echo "needs $(PY) (pybullet 3.2.7 has wheels for CPython 3.10/3.11 only)"; exit 1; }
	test -x $(BIN)/python || $(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q torch==2.13.0
	$(BIN)/pip install -q -e '.[dev]'
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/hearth demo $(ARGS)

test: $(STAMP)
	$(BIN)/python -m pytest -q $(ARGS)

proto: $(STAMP)
	$(BIN)/python -m hearth.msgs.generate

proto-check: $(STAMP)
	$(BIN)/python -m hearth.msgs.generate --check

bench: $(STAMP)
	for b in benchmarks/bench_*.py; do $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) build *.egg-info
