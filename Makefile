# gripbench: every target sets up its own virtual environment in .venv.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: venv report test test-fast lint typecheck bench bench-baseline bench-compare clean flask \
	notebooks

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	@# compile the numba kernels once (numba caches them with the package)
	$(BIN)/gripbench warmup
	touch $(STAMP)

venv: $(STAMP)

## The main job: the default benchmark report in reports/.
report: $(STAMP)
	$(BIN)/gripbench report --out reports

## What CI runs: ruff (style and docstrings), mypy (types), then the whole test suite
## (unit, property, notebook and short benchmark tests).
test: lint typecheck
	$(BIN)/python -m pytest

## A quick loop: the tests without the slow marks (no lint, no type check), under a minute
## on 2 cores; `make test` runs the slow ones too.
test-fast: $(STAMP)
	$(BIN)/python -m pytest -m "not slow" -q

## Full pytest-benchmark suites; JSON saved under .benchmarks/.
bench: $(STAMP)
	$(BIN)/python -m pytest benchmarks --benchmark-only --benchmark-autosave

## Save the full suites' results as the baseline bench-compare compares against.
BENCH        ?= benchmarks
BENCH_BASE   ?= .benchmarks/baseline.json
BENCH_SLOWER ?= 25
bench-baseline: $(STAMP)
	mkdir -p $(dir $(BENCH_BASE))
	$(BIN)/python -m pytest $(BENCH) --benchmark-only --benchmark-json=$(BENCH_BASE)

## Run the full suites again and compare each benchmark's median with the baseline's:
## the table shows both and their ratio; fails if one is more than BENCH_SLOWER % slower.
bench-compare: $(STAMP)
	$(BIN)/python -m pytest $(BENCH) --benchmark-only --benchmark-compare=$(BENCH_BASE) \
		--benchmark-compare-fail=median:$(BENCH_SLOWER)% \
		--benchmark-columns=median,min,max,rounds --benchmark-sort=name

## The paper's Fig. 3 alone (PNG + CSV in reports/).
flask: $(STAMP)
	$(BIN)/gripbench flask --out reports

## The notebooks executed, with their outputs, as HTML in reports/notebooks/.
notebooks: $(STAMP)
	mkdir -p reports/notebooks
	MPLBACKEND=Agg PYDEVD_DISABLE_FILE_VALIDATION=1 GRIPBENCH_NOTEBOOK_OUT=reports/notebooks \
		$(BIN)/jupyter nbconvert \
		--to html --execute --ExecutePreprocessor.timeout=1800 \
		--output-dir reports/notebooks notebooks/*.ipynb

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples

typecheck: $(STAMP)
	$(BIN)/mypy

clean:
	rm -rf $(VENV) reports .benchmarks
