# Slip workbench: `make report` and `make test` are all a fresh machine needs.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
STUDIES ?= $(wildcard pipelines/*.yaml)
PYTEST_ARGS ?=

.PHONY: setup report test test-fast bench lint clean browser weka

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q -e '.[dev]'
	$(PY) -m compileall -q workbench
	touch $(STAMP)

setup: $(STAMP)

# Debian's chromium for the end-to-end browser tests (skipped with a reason where apt is unavailable).
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null) \
	      || echo "chromium could not be installed; browser tests will skip"; \
	  else echo "not root or no apt-get: browser tests will skip"; fi; }

# Debian's weka (Weka 3.6.14) and a JDK for the live Weka parity suite (tests/selection/test_weka_live.py);
# without them that suite skips with a reason and the fixture suite (committed Weka outputs) still runs.
weka:
	@{ command -v java >/dev/null 2>&1 && command -v javac >/dev/null 2>&1 && [ -f /usr/share/java/weka.jar ]; } || { \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then \
	    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq weka default-jdk-headless >/dev/null) \
	      || echo "weka could not be installed; live Weka parity tests will skip (fixture tests still run)"; \
	  else echo "not root or no apt-get: live Weka parity tests will skip (fixture tests still run)"; fi; }

report: setup
	@$(PY) -m compileall -q workbench  # bytecode cached even where PYTHONDONTWRITEBYTECODE is set (start-up time)
	$(PY) -m workbench run-all $(STUDIES) --out reports

test: setup browser weka
	$(PY) -m pytest $(PYTEST_ARGS)

test-fast: setup
	$(PY) -m pytest -m "not slow" $(PYTEST_ARGS)

bench: setup weka
	$(PY) tests/bench/run_all.py

lint: setup
	$(PY) -m ruff check workbench tests

clean:
	rm -rf .workbench reports/*/ reports/index.html reports/bench* data/generated .pytest_cache
