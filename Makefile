# Archistat: `make run` serves the app, `make test` runs every test (browser tests included).
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
PY     := $(VENV)/bin/python
PORT   ?= 8866
export JUPYTER_PATH := $(CURDIR)/share/jupyter
# Small solver matrices: OpenBLAS threads only contend with other kernels (see lib/__init__.py).
export OPENBLAS_NUM_THREADS ?= 1

.PHONY: run test install install-dev browser bench clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(VENV)/.installed: requirements.txt | $(PY)
	$(PY) -m pip install --quiet -r requirements.txt
	touch $@

$(VENV)/.installed-dev: requirements-dev.txt $(VENV)/.installed
	$(PY) -m pip install --quiet -r requirements-dev.txt
	touch $@

install: $(VENV)/.installed
install-dev: $(VENV)/.installed-dev

# Debian's chromium for the browser tests, when missing and we are root (never `playwright install`).
browser:
	@if command -v chromium >/dev/null 2>&1 || [ -x /usr/bin/chromium ]; then :; \
	elif [ "$$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then \
	  echo "Installing Debian's chromium for the browser tests"; \
	  apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q chromium; \
	else echo "No chromium and not root: browser tests will skip (install Debian's chromium to run them)"; fi

run: $(VENV)/.installed
	@echo "Archistat: http://127.0.0.1:$(PORT)/"
	$(VENV)/bin/voila app.ipynb --port=$(PORT) --no-browser

test: $(VENV)/.installed-dev browser
	$(PY) -m pytest

bench: $(VENV)/.installed-dev browser
	for b in benchmarks/*.py; do $(PY) $$b || exit 1; done

clean:
	rm -rf $(VENV) .pytest_cache
