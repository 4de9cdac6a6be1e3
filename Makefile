# demshell: two commands set everything up on a fresh clone.
#   make demo   venv + dependencies + plugin, then the main benchmark job
#   make test   venv + dependencies + plugin, then the test suite
VENV    ?= .venv
PYTHON  ?= python3
PY      := $(VENV)/bin/python
PIP     := $(PY) -m pip
INSTALLED := $(VENV)/.demshell-installed
SOURCES := $(wildcard src/*.cpp src/*.h python/demshell/*.py) CMakeLists.txt $(wildcard cmake/*.cmake) pyproject.toml

.PHONY: all venv install test test-all demo bench clean

all: install

$(VENV)/.deps: requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --quiet --upgrade pip
	$(PIP) install --quiet -r requirements.txt
	touch $@

venv: $(VENV)/.deps

# build the plugin with CMake through scikit-build-core and install the package
$(INSTALLED): $(VENV)/.deps $(SOURCES)
	$(PIP) install --quiet --no-build-isolation --no-deps .
	touch $@

install: $(INSTALLED)

test: install
	$(PY) -m pytest -ra

# every test, the long stress ones too; robustness figures in results/stress
test-all: install
	DEMSHELL_STRESS_REPORT=results/stress $(PY) -m pytest -ra -m ""

# the thin-cylinder impact benchmark on 2 ranks, on a mesh whose mean force is within 15 %
# of the converged one: 17 around, graded along the axis (the 17 x 203 rings, 0.495 mm
# apart, over the top 30 mm where the folds form, growing by 1.1 per ring to 1 mm below:
# 2278 elements, the uniform 17 x 203's force to 0.5 %; the bench's default is the paper's
# 2652 elements, 17 x 156, +15 %)
demo: install
	$(VENV)/bin/demshell bench cylinder --np 2 --grid 17 203 --graded 4.9504950495049505e-4 30e-3 1e-3

# the cost suite (10^4-10^6 particles, serial and 2 ranks) and run time against error;
# results/perf/perf.{json,md,png} and accuracy.{json,md,png}
bench: install
	$(VENV)/bin/demshell perf
	$(VENV)/bin/demshell perf --accuracy

clean:
	rm -rf build results $(VENV)
