# `make run` and `make test`; `make docs` regenerates the shipped pages and figures (about
# 30 min of experiments) and the transcripts the docs' numbers come from; `make docs-output`
# only the transcripts that a shared machine can make. Each sets up .venv when it is missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test lint docs docs-output setup sysdeps clean

run: $(STAMP)
	$(BIN)/joistbt run

test: $(STAMP)
	OPENBLAS_NUM_THREADS=1 $(BIN)/python -m pytest -q -n 2 --dist loadgroup --no-loadscope-reorder

# The docs' tables and blocks of measured numbers sit below a mark <!-- output: COMMAND -->;
# docs/output/ keeps each command's output (tests/docs/docs_output.py writes it,
# tests/docs/test_outputs.py checks the docs against it). `make docs-output` runs them
# all (about 12 min on the shared 2-core machine) but those that need an idle machine,
# their numbers being timings of whole missions: joistbt bench mission, bench record and
# bench estimation (its cost line), which `make docs` runs too. Neither runs
# tests/mission/btcpp_trace.py, which needs BehaviorTree.CPP's check_export on the PATH
# (tests/mission/btcpp_check/README.md):
# `$(BIN)/python tests/docs/docs_output.py --only "python tests/mission/btcpp_trace.py"`.
DOCS_IDLE := "joistbt bench mission" "joistbt bench record" "joistbt bench estimation"
DOCS_NEEDS_BTCPP := "python tests/mission/btcpp_trace.py"
docs-output: $(STAMP)
	$(BIN)/python tests/docs/docs_output.py --skip $(DOCS_IDLE) $(DOCS_NEEDS_BTCPP)

# Commands write to ./out by default; only these explicit paths replace files in docs/.
WORKERS ?= 2
docs: $(STAMP)
	$(BIN)/joistbt experiments --out docs --workers $(WORKERS)
	$(BIN)/joistbt plot-climb -o docs/img/climb.png
	$(BIN)/joistbt plot-climb --height 0.13 --width 0.08 -o docs/img/climb_0.13x0.08.png
	$(BIN)/joistbt dump cross_joist --format png -o docs/img/cross_joist.png
	$(BIN)/joistbt behaviours --markdown -o docs/behaviours.md
	$(BIN)/python tests/docs/docs_output.py --skip $(DOCS_NEEDS_BTCPP)

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/python -m mypy

setup: $(STAMP)

# Debian packages the project needs (graphviz for tree pictures); installed only when missing.
sysdeps:
	@command -v dot >/dev/null 2>&1 || { \
	  echo "installing graphviz (dot is missing)"; \
	  if [ "$$(id -u)" = 0 ]; then apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq graphviz >/dev/null; \
	  else sudo apt-get update -qq && sudo DEBIAN_FRONTEND=noninteractive apt-get install -y -qq graphviz >/dev/null; fi; \
	} || echo "warning: could not install graphviz; 'joistbt dump --format png|svg' will say so"

$(STAMP): pyproject.toml | sysdeps
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $(STAMP)

clean:
	rm -rf $(VENV) out .pytest_cache
