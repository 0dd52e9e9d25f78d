# The whole set-up is these two targets: each installs what is missing, then runs.
SHELL := /bin/bash
PY    := .venv/bin/python
DEBS  := mesa-vulkan-drivers libvulkan1 glslang-tools vulkan-validationlayers xvfb xdotool weston \
         libx11-6 libx11-xcb1 libxcursor1 libxrandr2 libxinerama1 libxi6 libxext6 \
         chromium chromium-driver
STAMP := .venv/.installed
MESA  := .venv/mesa

.PHONY: demo test test-fast test-matrix deps debs mesa shaders lint bench clean

demo: deps
	@$(PY) -m vkengine demo

# The suite's Python processes (pytest and the hundreds of commands it starts) keep their
# compiled bytecode in .venv/pycache, also where PYTHONDONTWRITEBYTECODE is set: without it
# each one compiles the engine from source again (the CPU-only lane took twice as long).
PYCACHE := env -u PYTHONDONTWRITEBYTECODE PYTHONPYCACHEPREFIX=$(CURDIR)/.venv/pycache

# Two pytest processes side by side, each a half of the test folders (tools/run_tests.py);
# JOBS=1 runs one, and so does a PYTEST_ARGS that names a test path.
test: deps
	@$(PYCACHE) $(PY) tools/run_tests.py $(PYTEST_ARGS)

# The CPU-only lane: the tests marked neither vulkan nor window (every module writes its
# marks; tests/conftest.py checks them); it needs only the virtualenv, not the Vulkan
# packages, Mesa or Xvfb.
test-fast: $(STAMP)
	@$(PYCACHE) $(PY) tools/run_tests.py -m "not vulkan and not window" $(PYTEST_ARGS)

# The suite on every supported Python present, and on the lowest and newest dependencies
# (tools/test_matrix.py; one virtualenv a lane under .venv-matrix/). LANES=py3.12,lowest
# runs only those; PYTEST_ARGS as for test.
test-matrix: deps
	@$(PYCACHE) $(PY) tools/test_matrix.py $(if $(LANES),--lanes $(LANES)) -- $(or $(PYTEST_ARGS),-q)

deps: debs $(STAMP) mesa

# Debian packages: only those missing are installed; the check itself takes milliseconds.
debs:
	@missing=$$(for p in $(DEBS); do dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed' || echo $$p; done); \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" != 0 ]; then \
	    echo "make: these Debian packages are missing and installing them needs root: $$missing"; \
	    echo "make: run 'sudo apt-get install $$missing' (or run make as root)"; exit 1; \
	  fi; \
	  echo "make: installing Debian packages: $$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing >/dev/null || exit 1; \
	fi

# The virtualenv, with the project installed editable and its test extra; redone only when
# pyproject.toml changes.
$(STAMP): pyproject.toml
	@echo "make: creating .venv and installing the project (editable, with [test])"
	@test -x $(PY) || python3 -m venv .venv
	@$(PY) -m pip install -q --upgrade pip >/dev/null
	@$(PY) -m pip install -q -e '.[test]'
	@touch $@

# Mesa 25's lavapipe (windows 1.4-2.4x faster than with Debian 12's 22.3) unpacked from
# the backports suite into $(MESA), without changing the system's packages or sources;
# nothing is fetched where the system Mesa is new enough (Debian 13) or VKENGINE_SYSTEM_MESA=1
# is set. Any failure leaves the system driver in use. Under a second once done.
mesa: debs $(STAMP)
	@$(PY) tools/fetch_mesa.py $(MESA)

shaders: deps
	@$(PY) shaders/compile.py

# ruff, then mypy with pyproject.toml's [tool.mypy] (generator and vkengine.scene strict).
# Both come with the [test] extra: the virtualenv is all it needs (no Vulkan, no X server).
lint: $(STAMP)
	@.venv/bin/ruff check .
	@.venv/bin/mypy

bench: deps
	@for b in benchmarks/bench_*.py; do echo "== $$b"; $(PY) $$b || exit 1; done

clean:
	rm -rf .venv .venv-matrix out
