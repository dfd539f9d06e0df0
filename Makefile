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

.PHONY: install test test-benchmarks lint demo clean-store

$(VENV)/.installed: pyproject.toml Makefile $(CONSTRAINTS)
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet --no-compile -c $(CONSTRAINTS) "$(TORCH)"
	$(PY) -m pip install --quiet --no-compile -c $(CONSTRAINTS) -e ".[dev,cluster,ogbench]"
	$(PY) -m pip install --quiet --no-compile -c $(CONSTRAINTS) --no-deps "$(METAWORLD)"
	@# pip byte-compiles one file at a time; compileall uses every core (68 s for the three installs against
	@# 85 s here). A file that is not Python 3, which pip skips too, makes compileall exit 1.
	-$(PY) -m compileall -q -j 0 "$$($(PY) -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')" > /dev/null
	touch $@

install: $(VENV)/.installed

MYPY_PATHS := htmcli stages artifacts benchmarks tools
# mypy's worker processes: without a cache (a fresh clone) one takes 49 s here, two 31 s.
MYPY_WORKERS ?= 2

lint: install
	$(PY) -m ruff check .
	$(PY) -m ruff format --check .
	$(PY) -m mypy --num-workers $(MYPY_WORKERS) $(MYPY_PATHS)
	for script in benchmarks/*.sh tools/*.sh; do bash -n "$$script" || exit 1; done

test: lint
	$(PY) -m pytest -n $(TEST_WORKERS) --dist worksteal

test-benchmarks: install
	$(PY) -m pytest -m benchmark_script

demo: install
	@$(VENV)/bin/htm run --domain wall --preset quick --store $(STORE) --json \
		| $(PY) -c "import json, sys; print('report page:', json.load(sys.stdin)['report'])"

clean-store:
	rm -rf $(STORE)
