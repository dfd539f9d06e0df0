# Set-up and checks on a fresh machine: `make test` and `make demo` create the virtual environment if needed.
VENV ?= .venv
PY := $(VENV)/bin/python
TORCH ?= torch==2.13.0
# Sawyer scene files for the arm domain, read from the installed package (its code is never imported).
METAWORLD ?= metaworld==3.1.1
STORE ?= htm-store
# Test processes of `make test` (pytest-xdist); the suite's tests are independent of one another. An idle
# process takes queued tests from a busy one (`--dist worksteal`), so the slow tests, sorted first, do not
# all land in one process's share.
TEST_WORKERS ?= 2
# The exact versions the documented figures were measured with (shipped in the package for `htm doctor`).
CONSTRAINTS := htmcli/constraints.txt
export MUJOCO_GL ?= egl

.PHONY: install style lint test test-benchmarks demo clean-store

$(VENV)/.installed: pyproject.toml Makefile $(CONSTRAINTS)
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -c $(CONSTRAINTS) "$(TORCH)"
	$(PY) -m pip install --quiet -c $(CONSTRAINTS) -e ".[dev,cluster,ogbench]"
	$(PY) -m pip install --quiet -c $(CONSTRAINTS) --no-deps "$(METAWORLD)"
	touch $@

install: $(VENV)/.installed

MYPY_PATHS := htmcli stages artifacts benchmarks tools

style: install
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	for script in benchmarks/*.sh tools/*.sh; do bash -n "$$script" || exit 1; done

lint: style
	$(PY) -m mypy $(MYPY_PATHS)

# mypy runs beside the suite: without a cache it keeps one core busy for about 50 s, and the suite leaves
# about a fifth of the two cores idle while its tests wait on the processes they start. Either failing
# fails the target; mypy's report is printed after the suite's.
test: style
	@echo "$(PY) -m mypy $(MYPY_PATHS) &  $(PY) -m pytest -n $(TEST_WORKERS) --dist worksteal"
	@$(PY) -m mypy $(MYPY_PATHS) > $(VENV)/mypy.log 2>&1 & types=$$!; \
	$(PY) -m pytest -n $(TEST_WORKERS) --dist worksteal; tests=$$?; \
	wait $$types; typed=$$?; echo "mypy:"; cat $(VENV)/mypy.log; \
	test $$tests -eq 0 && test $$typed -eq 0

test-benchmarks: install
	$(PY) -m pytest -m benchmark_script

demo: install
	@$(VENV)/bin/htm run --domain wall --preset quick --store $(STORE) --json \
		| $(PY) -c "import json, sys; print('report page:', json.load(sys.stdin)['report'])"

clean-store:
	rm -rf $(STORE)
