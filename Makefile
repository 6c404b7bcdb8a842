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

# pytest in two passes: every test but the latency and memory gates on PYTEST_WORKERS processes (pytest-xdist;
# a file's tests stay in one process, with their module's server or browser), then the gates (marked serial)
# alone, whose margins assume the machine's cores are theirs, with the schema fuzzing (xdist cannot split it). $(1): a marker expression to narrow both passes.
# pytest_rc is the first failing pass's status; a pass that collects no test (5) fails too.
PYTEST_WORKERS ?= 2
PYTEST_PASSES = \
	$(VENV_PYTHON) -m pytest tests -m '$(1)not serial' -n $(PYTEST_WORKERS) --dist loadfile || pytest_rc=$$?; \
	$(VENV_PYTHON) -m pytest tests -m '$(1)serial' || { rc=$$?; [ "$$pytest_rc" -ne 0 ] || pytest_rc=$$rc; }; \
	if [ "$$pytest_rc" -eq 5 ]; then echo "make: a pytest pass collected no tests; that counts as a failure" >&2; fi

pytest: $(TEST_STAMP) ## Run the pytest suite alone (both passes)
	@pytest_rc=0; $(call PYTEST_PASSES,); exit $$pytest_rc

# The lint gate, for `lint` and `test`: each check runs even when one before it fails, so that one run shows
# every finding; lint_rc is 1 if any failed. Shell text rather than a recursive make, so `make -n test` runs nothing.
LINT_CHECKS = lint_rc=0; \
	$(VENV)/bin/ruff check . || lint_rc=1; \
	$(VENV)/bin/ruff format --check . || lint_rc=1; \
	$(VENV)/bin/mypy || lint_rc=1

lint: $(TEST_STAMP) ## Lint and type-check: ruff check, ruff format --check, mypy (strict on core/, service/ and rotation_client/)
	@$(LINT_CHECKS); exit $$lint_rc

# The lint gate runs first; a failure there fails the target but lets pytest and the smoke test run too.
test: system-deps $(TEST_STAMP) ## Set up everything, lint, run the whole suite and the container smoke test
	@pytest_rc=0; smoke_rc=0; start=$$SECONDS; \
	$(LINT_CHECKS); lint_s=$$((SECONDS - start)); \
	$(call PYTEST_PASSES,); pytest_s=$$((SECONDS - start - lint_s)); \
	bash scripts/docker_smoke.sh || smoke_rc=$$?; smoke_s=$$((SECONDS - start - lint_s - pytest_s)); \
	echo "make test: lint exit $$lint_rc, pytest exit $$pytest_rc, container smoke test exit $$smoke_rc" \
		"(lint $${lint_s} s, pytest $${pytest_s} s, container $${smoke_s} s)"; \
	[ "$$lint_rc" -eq 0 ] && [ "$$pytest_rc" -eq 0 ] && [ "$$smoke_rc" -eq 0 ]

docker-smoke: system-deps ## Build the image and check the running container
	bash scripts/docker_smoke.sh

lint-docker: $(TEST_STAMP) ## Lint the Dockerfile (hadolint, warning level)
	$(VENV)/bin/hadolint --failure-threshold warning Dockerfile

# Every benchmark in turn; only wrk (for bench_service) and Chromium (for bench_playground) are installed, and no
# image is built.
BENCHMARKS = bench_core bench_single bench_interpolate bench_rigid bench_service bench_request_path bench_binary \
	bench_cli bench_client bench_playground bench_frames
bench: $(TEST_STAMP) ## Run every benchmark (figures in docs/benchmarks.md); installs wrk, Chromium and the peers, builds no image
	bash scripts/install_system_deps.sh wrk chromium
	$(PIP) install --quiet -e '.[test,bench]'
	@for name in $(BENCHMARKS); do \
		echo "==> benchmarks/$$name.py"; \
		env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE $(VENV_PYTHON) benchmarks/$$name.py || exit $$?; \
	done

# Everything that needs neither root nor Docker: the lint gate and every test but the browser (Chromium), load
# (wrk) and container (Docker) ones, which need Debian packages; `make test` runs those too.
check: $(TEST_STAMP) ## Lint and run every test that needs neither root nor Docker (says what it left out)
	@pytest_rc=0; \
	$(LINT_CHECKS); \
	$(call PYTEST_PASSES,not browser and not load and not docker and ); \
	echo "make check: left out the Debian packages (apt), the browser tests (Chromium), the load tests (wrk) and the container smoke test (Docker); make test runs them, as root"; \
	echo "make check: lint exit $$lint_rc, pytest exit $$pytest_rc"; \
	[ "$$lint_rc" -eq 0 ] && [ "$$pytest_rc" -eq 0 ]

clean: ## Remove build leftovers and the install stamps (keeps .venv)
	rm -rf build *.egg-info .pytest_cache artifacts $(INSTALL_STAMP) $(TEST_STAMP)
