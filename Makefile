# Rotation Service developer tasks. CI runs `make test` (through .ci/run).
#
# Every target does its own set-up on a fresh Debian machine and is cheap to
# repeat: the virtual environment is made once, and the project is reinstalled
# only when pyproject.toml changes (stamp files inside the venv).

SHELL := /bin/bash
.SHELLFLAGS := -euo pipefail -c
.DEFAULT_GOAL := help

PYTHON ?= python3
VENV ?= .venv
VENV_PYTHON := $(VENV)/bin/python
PIP := $(VENV_PYTHON) -m pip
INSTALL_STAMP := $(VENV)/.installed
TEST_STAMP := $(VENV)/.installed-test

.PHONY: help serve test check lint system-deps pytest docker-smoke lint-docker bench clean

help: ## List the targets
	@awk 'BEGIN { FS = ":.*## " } /^[a-z-]+:.*## / { printf "  %-13s %s\n", $$1, $$2 }' $(MAKEFILE_LIST)

$(VENV_PYTHON):
	@$(PYTHON) -c 'import ensurepip, venv' 2>/dev/null || bash scripts/install_system_deps.sh python3 python3-venv
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip

$(INSTALL_STAMP): pyproject.toml | $(VENV_PYTHON)
	$(PIP) install -e .
	touch $@

$(TEST_STAMP): pyproject.toml | $(VENV_PYTHON)
	$(PIP) install -e '.[test]'
	touch $@ $(INSTALL_STAMP)

system-deps: ## Install the Debian packages the tests need (skips what is there)
	bash scripts/install_system_deps.sh

serve: $(INSTALL_STAMP) ## Serve the API on 127.0.0.1:8000 (ROTATION_SERVICE_* settings apply)
	ROTATION_SERVICE_HOST=$${ROTATION_SERVICE_HOST:-127.0.0.1} \
	ROTATION_SERVICE_PORT=$${ROTATION_SERVICE_PORT:-8000} \
	exec $(VENV_PYTHON) -m service

# The checking stages (scripts/run_checks.sh says how they run): the lint gate; pytest in two passes, every test but
# the gates on PYTEST_WORKERS processes with the schema fuzzing beside them, then the latency, load and memory gates
# alone; and for `test`, the container smoke test beside lint and the first pass. Each stage runs even when one
# before it fails; the last two lines give each stage's exit status and seconds.
PYTEST_WORKERS ?= 2
RUN_CHECKS = VENV=$(VENV) PYTEST_WORKERS=$(PYTEST_WORKERS) bash scripts/run_checks.sh
CHECK_LEAVES_OUT = make check: left out the Debian packages (apt), the browser tests (Chromium), the load tests \
	(wrk), the emulated-CPU test (qemu) and the container smoke test (Docker); make test runs them, as root

pytest: $(TEST_STAMP) ## Run the pytest suite alone (both passes)
	$(RUN_CHECKS) --name 'make pytest' --pytest

lint: $(TEST_STAMP) ## Lint and type-check: ruff check, ruff format --check, mypy (strict on core/, service/ and rotation_client/)
	$(RUN_CHECKS) --name 'make lint' --lint

test: system-deps $(TEST_STAMP) ## Set up everything, lint, run the whole suite and the container smoke test
	$(RUN_CHECKS) --name 'make test' --smoke --lint --pytest

docker-smoke: system-deps ## Build the image and check the running container
	bash scripts/docker_smoke.sh

lint-docker: $(TEST_STAMP) ## Lint the Dockerfile (hadolint, warning level)
	$(VENV)/bin/hadolint --failure-threshold warning Dockerfile

# Every benchmark in turn; only wrk (for bench_service), Chromium (for bench_playground) and SLEEF's headers (for
# bench_trig) are installed, and no image is built.
BENCHMARKS = bench_core bench_single bench_interpolate bench_rigid bench_service bench_request_path bench_binary \
	bench_cli bench_client bench_playground bench_frames bench_trig
bench: $(TEST_STAMP) ## Run every benchmark (figures in docs/benchmarks.md); installs wrk, Chromium, SLEEF and the peers, builds no image
	bash scripts/install_system_deps.sh wrk chromium libsleef-dev
	$(PIP) install --quiet -e '.[test,bench]'
	@for name in $(BENCHMARKS); do \
		echo "==> benchmarks/$$name.py"; \
		env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE $(VENV_PYTHON) benchmarks/$$name.py || exit $$?; \
	done

# Everything that needs neither root nor Docker: the lint gate and every test but the browser (Chromium), load
# (wrk) and container (Docker) ones, which need Debian packages; `make test` runs those too.
check: $(TEST_STAMP) ## Lint and run every test that needs neither root nor Docker (says what it left out)
	@echo "$(CHECK_LEAVES_OUT)"
	@rc=0; $(RUN_CHECKS) --name 'make check' --lint --pytest \
		--narrow 'not browser and not load and not docker and not emulator and ' || rc=$$?; \
	echo "$(CHECK_LEAVES_OUT)"; exit $$rc

clean: ## Remove build leftovers and the install stamps (keeps .venv)
	rm -rf build *.egg-info .pytest_cache artifacts $(INSTALL_STAMP) $(TEST_STAMP)
