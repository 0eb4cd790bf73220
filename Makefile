# Quarter- and full-car suspension study. GNU make; needs only python3.11 + pip.
# `make study` / `make test` create .venv on first use.

PYTHON ?= python3
VENV   := .venv
VPY    := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

# Headless matplotlib for the runner and the tests. (Notebook kernels started by
# the study runner draw with the inline backend, so figures still land in the
# executed notebooks and the HTML reports.)
HEADLESS := MPLBACKEND=Agg

# 64 MB kept free at the top of glibc's heap, and arrays up to 32 MB taken from it rather than
# fresh mmaps, so that the simulations' large arrays do not page-fault each time
# (engine.MALLOC_ENVIRONMENT says why; results are unchanged).
export MALLOC_TOP_PAD_ ?= 67108864
export MALLOC_MMAP_THRESHOLD_ ?= 33554432

.DEFAULT_GOAL := help
.PHONY: help venv test study lab bench quality probe references strip clean distclean sweep sweep-bench

help:
	@echo "make study       run every notebook -> output/index.html"
	@echo "make test        run the test suite"
	@echo "make lab         JupyterLab in notebooks/"
	@echo "make bench       run bench/run_benchmarks.py (speed-ups over a per-design lsim loop)"
	@echo "make quality     run bench/ga_quality.py (GA against differential evolution, 5 seeds)"
	@echo "make probe       run bench/probe_boundaries.py (bad inputs at every boundary: clear errors only)"
	@echo "make references  rerun at default parameters and refresh data/reference/ and figures/"
	@echo "make sweep SPEC=x.yaml  run a parameter sweep on dask (JOBS=N, SCHEDULER=tcp://host:8786)"
	@echo "make sweep-bench run bench/sweep_bench.py (dask engine against serial, study -j 2 against -j 1)"
	@echo "make strip       strip outputs and metadata from notebooks/*.ipynb"
	@echo "make clean       remove output/ and caches (keeps .venv)"
	@echo "make distclean   clean, and remove .venv"

venv: $(STAMP)

# Re-installs only when requirements.txt or pyproject.toml change. Everything
# goes into .venv; nothing is registered globally. ipykernel's wheel puts the
# `python3` kernelspec into .venv/share/jupyter, and Jupyter prefers it inside
# a venv, so notebooks run by this venv's python (tests check it).
$(STAMP): requirements.txt pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "Python >= 3.11 needed, $(PYTHON) is " + sys.version.split()[0])'
	test -x $(VPY) || $(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install --quiet -r requirements.txt
	$(VPY) -m pip install --quiet --no-deps -e .
	touch $@

test: venv
	$(HEADLESS) $(VPY) -m pytest -ra

# Notebooks run in parallel, one per core; `make study JOBS=1` runs them one by one.
JOBS ?=
study: venv
	$(HEADLESS) $(VPY) -m suspension_helpers.study $(if $(JOBS),-j $(JOBS))

references: venv
	$(HEADLESS) $(VPY) -m suspension_helpers.study --update-references $(if $(JOBS),-j $(JOBS))

sweep: venv
	@test -n "$(SPEC)" || { echo "usage: make sweep SPEC=spec.yaml [JOBS=N] [SCHEDULER=tcp://host:8786]" >&2; exit 2; }
	$(HEADLESS) $(VPY) -m suspension_helpers.sweep $(SPEC) $(if $(SCHEDULER),--scheduler $(SCHEDULER),$(if $(JOBS),-j $(JOBS)))

sweep-bench: venv
	$(HEADLESS) $(VPY) bench/sweep_bench.py

# Jupyter refuses to start as root without --allow-root (containers often run as root);
# it is passed only when the effective uid is 0.
lab: venv
	cd notebooks && if [ "$$(id -u)" -eq 0 ]; then set -- --allow-root; fi && exec "$(abspath $(VENV))/bin/jupyter" lab "$$@"

bench: venv
	$(VPY) bench/run_benchmarks.py

quality: venv
	$(VPY) bench/ga_quality.py --seeds 5

probe: venv
	$(HEADLESS) $(VPY) bench/probe_boundaries.py

strip: venv
	$(VPY) tools/strip_notebooks.py

clean:
	rm -rf output .pytest_cache build *.egg-info suspension_helpers/*.egg-info
	find . -path ./$(VENV) -prune -o \( -name __pycache__ -o -name .ipynb_checkpoints \) -type d -prune -exec rm -rf {} +

distclean: clean
	rm -rf $(VENV)
