# Archistat: `make run` serves the app, `make test` runs every test (browser tests included),
# `make hub` starts JupyterHub on this machine (deploy/jupyterhub), `make screenshots` writes the
# README's pictures from the running app.
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
PY     := $(VENV)/bin/python
PORT   ?= 8866
# Preheated kernels Voila keeps ready (each has already run app.ipynb). On 2 cores, 4 serve the
# first visitors of a class at once without cold starts and cost about 0.5 GB (benchmarks/serving.py);
# a burst larger than the pool starts the rest cold. POOL=0 turns preheating off.
POOL   ?= 4
# FORK=1 (the default): served kernels are forked from one warm process that has imported ipykernel
# and the app's modules and built the app once (lib/serving.py KernelFactory, App.ready): a page's
# kernel only shows that app, so a class costs about what a bare one-Label notebook does
# (benchmarks/serving.py). A forked kernel runs the code the warm process loaded: when a file
# under lib/ or examples/ changes, the next page starts a new warm process (about 1 CPU-s, once)
# and runs the edited code; open pages keep theirs. FORK=0 starts every kernel as a new process.
FORK   ?= 1
HUB_AUTH ?= tmp
PROXY  := deploy/jupyterhub/node_modules/.bin/configurable-http-proxy
export JUPYTER_PATH := $(CURDIR)/share/jupyter
# deploy/voila/voila.py: served kernels without the debugger, templates compiled once, static files
# gzipped and ?v= files cached for a year (lib/serving.py).
export JUPYTER_CONFIG_PATH := $(CURDIR)/deploy/voila
# Small solver matrices: OpenBLAS threads only contend with other kernels (see lib/__init__.py).
export OPENBLAS_NUM_THREADS ?= 1

.PHONY: run test install install-dev install-hub hub browser bench screenshots clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(VENV)/.installed: requirements.txt | $(PY)
	$(PY) -m pip install --quiet -r requirements.txt
	touch $@

# The project itself, editable (pyproject.toml): every process of .venv imports this checkout's
# `lib` from any folder (a Dask worker, a hub user's server, a script in scripts/).
$(VENV)/.installed-project: pyproject.toml requirements.txt $(VENV)/.installed
	$(PY) -m pip install --quiet --no-deps -e .
	touch $@

# Static files gzipped once, at install, beside themselves in .venv (lib/serving.py): the server
# then sends the .gz to every browser without compressing anything per visit.
$(VENV)/.precompressed: $(VENV)/.installed $(VENV)/.installed-project
	$(PY) -m lib.serving precompress
	touch $@

# requirements-dev.txt includes deploy/requirements-hub.txt: the hub's test needs JupyterHub.
$(VENV)/.installed-dev: requirements-dev.txt deploy/requirements-hub.txt $(VENV)/.installed
	$(PY) -m pip install --quiet -r requirements-dev.txt
	touch $@

$(VENV)/.installed-hub: deploy/requirements-hub.txt $(VENV)/.installed
	$(PY) -m pip install --quiet -r deploy/requirements-hub.txt
	touch $@

# configurable-http-proxy from npm, exactly as pinned in deploy/jupyterhub/package-lock.json.
$(PROXY): deploy/jupyterhub/package.json deploy/jupyterhub/package-lock.json
	npm ci --prefix deploy/jupyterhub --no-audit --no-fund --loglevel=error
	touch $@

install: $(VENV)/.installed $(VENV)/.installed-project $(VENV)/.precompressed
install-dev: $(VENV)/.installed-dev
install-hub: $(VENV)/.installed-hub $(PROXY)

# Debian's chromium for the browser tests, when missing and we are root (never `playwright install`).
browser:
	@if command -v chromium >/dev/null 2>&1 || [ -x /usr/bin/chromium ]; then :; \
	elif [ "$$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then \
	  echo "Installing Debian's chromium for the browser tests"; \
	  apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium; \
	else echo "No chromium and not root: browser tests will skip (install Debian's chromium to run them)"; fi

run: $(VENV)/.installed $(VENV)/.installed-project $(VENV)/.precompressed
	@echo "Archistat: http://127.0.0.1:$(PORT)/ (pool of $(POOL) preheated kernels)"
	$(VENV)/bin/voila app.ipynb --port=$(PORT) --no-browser \
	  $(if $(filter 0,$(POOL)),--VoilaConfiguration.preheat_kernel=False,--VoilaConfiguration.default_pool_size=$(POOL)) \
	  --ServedKernelSpecManager.fork_kernels=$(if $(filter 1,$(FORK)),True,False)

# JupyterHub on 127.0.0.1:PORT with a local spawner (HUB_AUTH=tmp, lti or dummy; see
# deploy/jupyterhub/jupyterhub_config.py). Every user's server opens the app through Voila.
hub: install-hub $(VENV)/.installed-project $(VENV)/.precompressed
	@echo "JupyterHub: http://127.0.0.1:$(PORT)/ (authentication: $(HUB_AUTH))"
	ARCHISTAT_HUB_PORT=$(PORT) ARCHISTAT_HUB_AUTH=$(HUB_AUTH) $(VENV)/bin/jupyterhub -f deploy/jupyterhub/jupyterhub_config.py

# The tests that need no browser on every core, at most 4 (pytest-xdist; --dist loadscope keeps a
# module's tests in one worker, so its module fixtures are made once), then the browser tests one at a
# time (each starts Voila servers and Chromium). Both parts run, each with its own summary; make test
# fails with the first failing part's status. OPENBLAS_NUM_THREADS=1 (exported above) reaches the
# workers: they are children of pytest.
test: $(VENV)/.installed-dev $(VENV)/.installed-project $(VENV)/.precompressed $(PROXY) browser
	workers=$$(nproc 2>/dev/null || echo 2); [ "$$workers" -gt 4 ] && workers=4; \
	$(PY) -m pytest -n "$$workers" --dist loadscope -m "not browser"; fast=$$?; \
	$(PY) -m pytest -m browser; slow=$$?; \
	if [ "$$fast" -ne 0 ]; then exit "$$fast"; fi; exit "$$slow"

# The README's pictures from the running app, one per tab, Chromium at 1280x800 (docs/*.png).
screenshots: $(VENV)/.installed-dev $(VENV)/.installed-project $(VENV)/.precompressed browser
	$(PY) scripts/screenshots.py --out docs

bench: $(VENV)/.installed-dev $(VENV)/.installed-project browser
	for b in benchmarks/*.py; do $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) .pytest_cache deploy/jupyterhub/node_modules deploy/jupyterhub/run
