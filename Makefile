# Two commands on a fresh machine with Python 3.11+ and make:
#   make lab    create .venv, install environment.txt, start JupyterLab on notebooks/ (opens 00_index.ipynb)
#   make test   create/update .venv, add the test oracles, run unit tests + every notebook (nbval)
#               + the browser (UI) tests when /usr/bin/chromium is there (else one line says how);
#               the quick tier: FULL=1 adds the slow tests (CI runs make test FULL=1)
#   make demo NB=<notebook>   one notebook as a code-hidden Voila dashboard (classroom mode)
# Both are idempotent: installs are keyed on the content of the requirement files.

PYTHON  ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
VPY     := $(BIN)/python
# Stamp names carry a hash of the files they depend on, so an edit re-installs and nothing else does.
RUN_KEY  := $(shell cat environment.txt pyproject.toml | sha256sum | cut -c1-16)
TEST_KEY := $(shell cat environment.txt pyproject.toml tests/reference-requirements.txt tests/ui-requirements.txt | sha256sum | cut -c1-16)
RUN_STAMP  := $(VENV)/.stamp-runtime-$(RUN_KEY)
TEST_STAMP := $(VENV)/.stamp-test-$(TEST_KEY)
PYTEST_ARGS ?=
# A cell that hangs fails after 5 minutes instead of holding CI. tests/nbval_outputs.py compares the
# text outputs of every cell with the committed ones (determinism; NBVAL_CHECK_OUTPUT cells exactly,
# the others up to one unit in the last printed digit, or exactly with NB_OUTPUTS=exact).
NBVAL := --nbval-lax --nbval-current-env --nbval-sanitize-with tests/nbval_sanitize.cfg --nbval-cell-timeout=300 \
         -p tests.nbval_outputs
SEEDMAP_JSON := $(VENV)/seedmap-results.json
LAB_PORT ?= 8888
# Classroom mode (make demo): Voila flags, the same as DEMO_ARGS in tests/ui/ui_servers.py.
DEMO_PORT  ?= 8866
# --VoilaExecutor.timeout=20 bounds the nbclient widget-cell stall (jupyter/nbclient#312) to 20 s.
DEMO_FLAGS := --Voila.ip=127.0.0.1 --theme=light --strip_sources=True --show_tracebacks=True --VoilaExecutor.timeout=20
DEMO_NB     = $(if $(wildcard $(NB)),$(NB),notebooks/$(basename $(notdir $(NB))).ipynb)
# JupyterLab refuses to run as root without --allow-root (containers, CI machines).
ROOT_FLAG := $(if $(filter 0,$(shell id -u)),--allow-root,)

export MPLBACKEND := Agg
# Bytecode caches (__pycache__/, git-ignored) are written even where the environment asks not to
# (PYTHONDONTWRITEBYTECODE=1 in some containers): without them every process compiles helpers/ again
# and pytest rewrites the asserts of every test module again, about 10 s per pytest process.
unexport PYTHONDONTWRITEBYTECODE
export PYDEVD_DISABLE_FILE_VALIDATION := 1

.PHONY: lab test unit ui demo nbtest determinism notebooks seedmap bench venv clean help

help:
	@echo "make lab        start JupyterLab on notebooks/, opened on the index 00_index.ipynb (creates .venv on first use)"
	@echo "make test       unit tests + all notebooks under nbval + browser tests + seed-equation summary (quick tier)"
	@echo "make test FULL=1  the same with the slow tests and every chapter's exercise in the browser (what CI runs)"
	@echo "make ui         only the browser tests: every notebook and widget in JupyterLab + the Voila demo"
	@echo "make demo NB=A_matrix_algebra   serve one notebook as a code-hidden dashboard (Voila)"
	@echo "make notebooks  re-execute every notebook in place (deterministic, normalized)"
	@echo "make determinism  re-execute every notebook and require exactly its committed text outputs"
	@echo "make seedmap    which seed equations are checked by a passing test"
	@echo "make bench      benchmarks side by side with the references -> tests/benchmarks/RESULTS.md (QUICK=1: smoke run)"
	@echo "make clean      remove .venv and caches"

$(VENV)/pyvenv.cfg:
	$(PYTHON) -c 'import sys; assert sys.version_info >= (3, 11), "Python 3.11+ is required, found " + sys.version'
	$(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install --quiet --upgrade pip

# JupyterLab defaults for a classroom without network: no news or update-check toast.
LAB_OVERRIDES := $(VENV)/share/jupyter/lab/settings/overrides.json

# rfc3987-syntax: see environment.txt (4-6 s at every import of nbformat or jupyter_server, for a JSON-schema
# format no Jupyter schema uses).
DROP_SLOW_IMPORTS := $(VPY) -m pip uninstall --quiet --yes rfc3987-syntax 2>/dev/null || true
$(RUN_STAMP): $(VENV)/pyvenv.cfg
	$(VPY) -m pip install --quiet -r environment.txt
	$(DROP_SLOW_IMPORTS)
	mkdir -p $(dir $(LAB_OVERRIDES))
	echo '{"@jupyterlab/apputils-extension:notification": {"fetchNews": "false", "checkForUpdates": false}}' > $(LAB_OVERRIDES)
	rm -f $(VENV)/.stamp-runtime-*
	touch $@

$(TEST_STAMP): $(RUN_STAMP)
	$(VPY) -m pip install --quiet -r tests/reference-requirements.txt -r tests/ui-requirements.txt
	$(DROP_SLOW_IMPORTS)
	rm -f $(VENV)/.stamp-test-*
	touch $@

venv: $(RUN_STAMP)

# JupyterLab opens on the index (notebooks/00_index.ipynb; LAB_INDEX=<notebook> for another page).
# LAB_FLAGS are shared with the browser suite (tests/ui/ui_servers.py, LAB_FLAGS):
# notebook_shim (a JupyterLab dependency that only maps legacy NotebookApp config) reads every
# ServerApp trait when it links, the deprecated ServerApp.token among them, and voila's
# server extension makes traitlets' DeprecationWarnings visible (voila/__init__.py); nothing here
# has legacy config, so the shim is off and the warning is not emitted.
LAB_INDEX ?= 00_index.ipynb
LAB_FLAGS := --ServerApp.jpserver_extensions=notebook_shim=False
lab: $(RUN_STAMP)
	$(BIN)/jupyter lab --notebook-dir=notebooks --ip=127.0.0.1 --port=$(LAB_PORT) $(ROOT_FLAG) $(LAB_FLAGS) \
	  --LabApp.default_url=/lab/tree/$(LAB_INDEX) $(LAB_ARGS)

# The README's test command: three pytest processes at once, so that no core idles on a 2-core
# machine -- the unit tests (in the foreground; the seed-map line is printed last, from the tests
# that passed in this run), every notebook under nbval, and the browser suite (tests/ui), which
# mostly waits on the browser and its kernels. The notebooks' and the browser's logs are printed
# when all are done; the exit status is non-zero if any of the three failed.
# In this run the browser executes only each notebook's set-up, widget and exercise cells (nbval
# executes every cell beside it) and answers one exercise per chapter through the page;
# `make ui` keeps the defaults of tests/ui (every cell, two exercises).
# Two tiers. `make test` is the quick tier, for every commit: the unit tests but the slow ones
# (-m "not slow"; SLOW_TESTS in tests/conftest.py lists them and why; 25 hypothesis examples per
# property instead of 100), every notebook under nbval (text outputs; no figure is drawn: NB_IPYTHONDIR),
# and the browser suite answering the default two exercises through the page. `make test FULL=1`
# (what .ci/run calls) runs everything: the slow tests too, and an exercise of every chapter.
UI_LOG := $(VENV)/ui-tests.log
NB_LOG := $(VENV)/nbval.log
ifdef FULL
UNIT_SELECT :=
UNIT_ENV :=
UI_IN_TEST ?= UI_RUN=widgets UI_EXERCISES=all
else
UNIT_SELECT := -m "not slow"
UNIT_ENV := HYPOTHESIS_PROFILE=$${HYPOTHESIS_PROFILE:-quick}
UI_IN_TEST ?= UI_RUN=widgets
# The quick tier's nbval kernels draw no figure. They read the IPython profile in NB_IPYTHONDIR, whose
# InlineBackend.figure_formats is empty, so a displayed figure's output is its text/plain line
# ("<Figure size ... with N Axes>"): what nbval and tests/nbval_outputs.py compare (images never are).
# Drawing the static figures to PNG was 55% of the nbval run (all notebooks, quiet machine:
# 342 s -> 158 s; 03: 30.6 s -> 12.7 s), with the same 249 of 249 text outputs identical.
# What the quick tier then does not check is that every static figure draws: the full tier (CI)
# and `make notebooks` draw them all, and the browser suite draws every widget's figures.
# (an absolute path: the kernels start in notebooks/, where a relative one names no writable directory
# and IPython silently falls back to a temporary, empty profile)
NB_IPYTHONDIR := $(CURDIR)/$(VENV)/ipython-nbval-quick
NB_ENV := IPYTHONDIR=$(NB_IPYTHONDIR)
NB_PROFILE := mkdir -p $(NB_IPYTHONDIR)/profile_default && \
  echo 'c.InlineBackend.figure_formats = set()' > $(NB_IPYTHONDIR)/profile_default/ipython_kernel_config.py;
endif
# The run's wall time is judged at the end against the budget of BUDGETS["make test"] (tests/benchmarks/
# yardstick.py: 5 min for the quick tier on the reference machine), normalised by the yardstick timed
# just before the tests start (9 samples, about 4 s here).
YARDSTICK := PYTHONPATH=tests $(VPY) -m benchmarks.yardstick
test: $(TEST_STAMP)
	@rm -f $(SEEDMAP_JSON) $(UI_LOG) $(NB_LOG)
	@echo "$(if $(FULL),full tier (FULL=1): every test,quick tier: unit tests but the slow ones (make test FULL=1 runs them too)); notebooks (nbval) and browser tests (tests/ui) run in the background, their logs follow the unit tests"
	@y=$$($(YARDSTICK) --median 9); t0=$$(date +%s); \
	$(UI_IN_TEST) $(VPY) -m pytest -rs -p no:cacheprovider $(PYTEST_ARGS) tests/ui > $(UI_LOG) 2>&1 & ui=$$!; \
	$(NB_PROFILE) $(NB_ENV) $(VPY) -m pytest -p no:cacheprovider $(NBVAL) $(PYTEST_ARGS) notebooks > $(NB_LOG) 2>&1 & nb=$$!; \
	$(UNIT_ENV) $(VPY) -m pytest -p no:cacheprovider --ignore=tests/ui --seedmap-json=$(SEEDMAP_JSON) $(UNIT_SELECT) $(PYTEST_ARGS) tests; main=$$?; \
	wait $$nb; nbrc=$$?; wait $$ui; uirc=$$?; \
	echo "============================== notebooks (nbval) =============================="; \
	cat $(NB_LOG); \
	echo "============================== browser tests (tests/ui) =============================="; \
	cat $(UI_LOG); \
	$(VPY) -m helpers.seedmap --results $(SEEDMAP_JSON); \
	$(if $(FULL),echo "make test FULL=1: $$(( $$(date +%s) - t0 )) s (yardstick $$y s; the budget is for the quick tier)",$(YARDSTICK) --judge "make test" $$(( $$(date +%s) - t0 )) $$y); \
	test $$main -eq 0 && test $$nbrc -eq 0 && test $$uirc -eq 0

unit: $(TEST_STAMP)
	$(VPY) -m pytest -m "not ui" $(PYTEST_ARGS) tests

# Browser tests (tests/ui): Playwright driving Debian's chromium; skipped, with one line saying
# how to enable them, when /usr/bin/chromium (or UI_CHROMIUM=path) is missing.
ui: $(TEST_STAMP)
	$(VPY) -m pytest -rs $(PYTEST_ARGS) tests/ui

# Classroom mode: one notebook, code hidden, on http://127.0.0.1:$(DEMO_PORT)/ (Ctrl-C stops it).
demo:
	@test -n "$(NB)" || { echo "usage: make demo NB=<notebook>, e.g. NB=A_matrix_algebra or NB=notebooks/A_matrix_algebra.ipynb"; exit 2; }
	@test -f "$(DEMO_NB)" || { echo "make demo: no notebook $(DEMO_NB)"; exit 2; }
	@$(MAKE) --no-print-directory venv
	$(BIN)/voila $(DEMO_FLAGS) --port=$(DEMO_PORT) $(DEMO_ARGS) $(DEMO_NB)

nbtest: $(RUN_STAMP)
	$(VPY) -m pytest $(NBVAL) $(PYTEST_ARGS) notebooks

# Determinism (issue 20): re-executed, every notebook prints exactly its committed text outputs
# (run it on the machine that executed them with `make notebooks`; another machine's BLAS may move a
# last digit, which `make test` allows).
determinism: $(RUN_STAMP)
	NB_OUTPUTS=exact $(VPY) -m pytest -p no:cacheprovider $(NBVAL) $(PYTEST_ARGS) notebooks

notebooks: $(RUN_STAMP)
	$(VPY) tests/nbtools.py execute notebooks/*.ipynb

seedmap: $(TEST_STAMP)
	rm -f $(SEEDMAP_JSON)
	$(VPY) -m pytest -q -m seed_eq --seedmap-json=$(SEEDMAP_JSON) tests
	@$(VPY) -m helpers.seedmap --results $(SEEDMAP_JSON) --missing

# Benchmarks (tests/benchmarks/, never collected as tests): ours against the references in one process,
# widget and notebook timings, scaling laws. The full run rewrites tests/benchmarks/RESULTS.md and scaling.png;
# QUICK=1 runs tiny problems once and only prints (a unit test runs it so the code cannot rot).
bench: $(TEST_STAMP)
	PYTHONPATH=tests $(VPY) -m benchmarks $(if $(QUICK),--quick) $(BENCH_ARGS)

clean:
	rm -rf $(VENV) .pytest_cache */__pycache__ *.egg-info artifacts
