# Two commands set up a fresh machine: `make demo` runs the product, `make test` runs every test.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
DEMO_CONFIG := survey_configs/demo.yaml
DEMO_BUNDLE := build/demo
PORT ?= 5000
# Python may cache compiled modules: this machine's environment sets PYTHONDONTWRITEBYTECODE, which made every
# process of a test run (the CLI calls, gunicorn workers, report workers, browser-test servers) compile numpy,
# scipy, pandas and the project from source again (their imports took 10-12 s instead of 4.4). The caches
# (__pycache__) are ignored by git.
unexport PYTHONDONTWRITEBYTECODE

.PHONY: install python-deps node-deps system-deps web models bundle demo test test-python test-collect test-pytest test-alone test-web test-e2e test-install lint \
	lint-python lint-web bench results

install: system-deps python-deps node-deps

python-deps: $(VENV)/.installed
# uv resolves and installs the same packages from the same index as pip would, in a fraction of pip's time
# (pip spent 8-10 of the 40 minutes of a fresh `make test` here); pip only bootstraps it. uv compiles no
# bytecode (pip does): the first process that imports a module writes its cache (see PYTHONDONTWRITEBYTECODE
# above), which costs less than compiling every file of torch and scipy up front (uv --compile-bytecode).
$(VENV)/.installed: pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	test -x $(BIN)/uv || $(BIN)/pip install -q --disable-pip-version-check 'uv>=0.4'
	$(BIN)/uv pip install -q --python $(BIN)/python -e '.[all,dev]'
	touch $@

node-deps: node_modules/.installed
node_modules/.installed: package.json web/package.json package-lock.json
	npm ci --no-audit --no-fund --loglevel=error
	touch $@

# Debian packages the tests drive for real: Chromium (Playwright), the PostgreSQL server and nginx (the recipe).
system-deps:
	@command -v chromium >/dev/null 2>&1 || { apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium; }
	@ls /usr/lib/postgresql/*/bin/initdb >/dev/null 2>&1 || { apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q postgresql; }
	@test -x /usr/sbin/nginx || { apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q nginx; }

web: node-deps
	npm run build --workspace web

# The default LSTM checkpoints are committed; this retrains one only when it is missing.
models: python-deps
	test -f processing/models/deepmimic_lstm.pt || $(BIN)/jitterlab train-lstm --default --out processing/models/deepmimic_lstm.pt

bundle: python-deps models
	$(BIN)/jitterlab build $(DEMO_CONFIG) --out $(DEMO_BUNDLE)

# The demo's admin / jitterlab: weak passwords are allowed only with this setting (never on a server).
demo: export JITTERLAB_DEMO = 1
demo: install web bundle
	$(BIN)/jitterlab datasets
	$(BIN)/jitterlab evaluate --clips test --noise final --seeds 0 1 2 3 4
	$(BIN)/jitterlab publish $(DEMO_BUNDLE)
	$(BIN)/jitterlab admin create --username admin --password jitterlab --exist-ok
	@echo "Participant link: http://127.0.0.1:$(PORT)/s/demo    Admin: http://127.0.0.1:$(PORT)/admin (admin / jitterlab)"
	$(BIN)/jitterlab serve --port $(PORT)

# Steps that do not need each other run two at a time (two cores): the Python and npm installs (network and disk),
# then mypy (the longest: 60-90 s without its cache, so first) beside the web build, the demo bundle, eslint and
# one collection of the tests (test-collect), which writes the bytecode of everything the tests import (torch,
# SQLAlchemy, hypothesis...) once, instead of both pytest workers compiling the same files at once (a fresh clone's
# collection took 57 s instead of 23).
# pytest's shared part keeps both cores busy and runs by itself, Playwright too (two workers, each with its own
# server; JL_E2E_WORKERS=1 for one). The timed tests (`alone`) keep about one core busy (their load is paced), so
# vitest and the role installs run beside them. `-o web -o bundle`: built once above, not again for each later step.
SUBMAKE := $(MAKE) --no-print-directory
test: system-deps
	$(SUBMAKE) -j2 --output-sync=target python-deps node-deps
	$(SUBMAKE) -j2 --output-sync=target lint-python web bundle lint-web test-collect
	$(SUBMAKE) -o web -o bundle test-pytest
	$(SUBMAKE) -j3 --output-sync=target -o web -o bundle test-alone test-web test-install
	$(SUBMAKE) -o web -o bundle test-e2e

lint: lint-python lint-web

lint-python: python-deps
	$(BIN)/ruff check .
	$(BIN)/mypy
	$(BIN)/lint-imports

lint-web: node-deps
	npm run lint --workspace web

# Two workers (pytest-xdist): a module's tests, and all the modules that share a session artefact, stay on one
# worker (tests/conftest.py), so each trained model and built bundle is made once. The 20 slowest tests are listed.
# Tests marked `alone` compare a throughput or a latency against a bound: they run afterwards, in one process.
PYTEST_WORKERS ?= 2
test-python: test-pytest test-alone

test-collect: python-deps
	$(BIN)/pytest -q --collect-only -m "not alone" > /dev/null

test-pytest: python-deps
	$(BIN)/pytest -q -n $(PYTEST_WORKERS) --dist loadgroup --durations=20 -m "not alone"

test-alone: python-deps
	$(BIN)/pytest -q -m alone --durations=10

test-web: node-deps
	npm test --workspace web

test-e2e: web bundle
	@! grep -l '__jitterlab' web/dist/assets/*.js || { echo "web/dist: the production build carries the test hooks"; exit 1; }
	npm run e2e --workspace web

# Each role's install alone, in fresh venvs under build/venvs: the server install serves the demo bundle, the
# builder install (no torch) builds demo.yaml into the same bytes as build/demo.
test-install: web bundle
	PYTHON=$(PYTHON) bash tests/install/roles.sh

bench: python-deps
	for b in bench/bench_*.py bench/load_test.py; do $(BIN)/python $$b || exit 1; done
	npm run bench --workspace web

# With JITTERLAB_BANDAI=/path/to/Bandai-Namco-Research-Motiondataset/dataset (fetched outside the repository) the
# document gains its section "real motion capture" (dataset-1, the held-out test set); without it, it says how.
results: python-deps
	$(BIN)/jitterlab evaluate --results-md docs/results.md
