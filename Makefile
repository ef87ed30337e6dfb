# `make demo` and `make test` each create .venv/ when it is missing and install sp into it,
# with torch pinned to the CPU build through constraints.txt.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.sp-installed

.PHONY: demo test test-slow mutate bench clean

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -c constraints.txt -e '.[test]'
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/sp info scenes/blocks_model.sp
	$(BIN)/sp plan scenes/blocks_model.sp -o out/blocks_model.plan.json
	$(BIN)/sp check scenes/blocks_model.sp out/blocks_model.plan.json
	$(BIN)/sp show scenes/blocks_model.sp --plan out/blocks_model.plan.json -o out/blocks_model.plan.html -o out/blocks_model.plan.png

# two pytest-xdist workers, one test file each at a time (module fixtures and caches stay per file);
# tests use their own tmp_path, never shared files. `-n 0` runs in one process.
XDIST := -n 2 --dist loadfile

test: $(STAMP)
	$(BIN)/python -m pytest -q $(XDIST)

test-slow: $(STAMP)
	$(BIN)/python -m pytest -q $(XDIST) -m slow

mutate: $(STAMP)
	$(BIN)/python tools/mutate.py

bench: $(STAMP)
	$(BIN)/python benchmarks/run.py

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache .hypothesis out
