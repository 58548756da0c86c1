# The README's two commands are `make demo` and `make test`; both build the
# virtual environment they need on a fresh machine.

VENV ?= .venv
PYTHON ?= python3
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
PYTEST_ARGS ?=

.PHONY: venv demo test bench clean secrets

## native/ (the planner's compiled step, Rust) goes in first: the project depends on it
## and no package index has it. Building it needs cargo and fetches its pinned crates.
$(STAMP): pyproject.toml native/Cargo.toml native/Cargo.lock native/pyproject.toml $(wildcard native/src/*.rs)
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet --force-reinstall --no-deps ./native
	$(PY) -m pip install --quiet -e '.[dev]'
	touch $(STAMP)

venv: $(STAMP)

## The main job: router + every service on loopback, simulated robot and receiver.
demo: $(STAMP)
	$(VENV)/bin/handover demo

## The test suite (unit, property, integration over real Zenoh on loopback).
test: $(STAMP)
	$(PY) -m pytest $(PYTEST_ARGS)

## Benchmarks: each writes JSON to bench/results/.
bench: $(STAMP)
	for script in bench/bench_*.py; do $(PY) $$script || exit 1; done

## Credentials of the secured bus (compose): one per identity in secrets/, never committed.
## Existing ones are kept; `handover secrets --rotate [NAME ...]` replaces them.
secrets: $(STAMP)
	$(VENV)/bin/handover secrets --out secrets

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis

## Container images, built here from Debian's packages and a host-built wheelhouse,
## no container registry needed (docs/docker.md). Then: docker compose up.
COMPOSE ?= $(shell docker compose version >/dev/null 2>&1 && echo "docker compose" || echo docker-compose)
.PHONY: image
image: secrets
	bash docker/build-base.sh
	bash docker/wheelhouse.sh
	$(COMPOSE) build router  # every service runs this one image (handover:latest)
