# gripbench: every target sets up its own virtual environment in .venv.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: venv report test bench lint clean flask notebooks

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

venv: $(STAMP)

## The main job: the default benchmark report in reports/.
report: $(STAMP)
	$(BIN)/gripbench report --out reports

## The test suite (what CI runs): unit, property, notebook and short benchmark tests.
test: $(STAMP)
	$(BIN)/python -m pytest

## Full pytest-benchmark suites; JSON saved under .benchmarks/.
bench: $(STAMP)
	$(BIN)/python -m pytest benchmarks --benchmark-only --benchmark-autosave

## The paper's Fig. 3 alone (PNG + CSV in reports/).
flask: $(STAMP)
	$(BIN)/gripbench flask --out reports

## The notebooks executed, with their outputs, as HTML in reports/notebooks/.
notebooks: $(STAMP)
	mkdir -p reports/notebooks
	MPLBACKEND=Agg GRIPBENCH_NOTEBOOK_OUT=reports/notebooks $(BIN)/jupyter nbconvert \
		--to html --execute --ExecutePreprocessor.timeout=1800 \
		--output-dir reports/notebooks notebooks/*.ipynb

lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks

clean:
	rm -rf $(VENV) reports .benchmarks
