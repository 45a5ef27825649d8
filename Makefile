# ffct: `make run` and `make test` each create .venv on first use and install the
# project into it (editable, with the extras the job needs; the build copies urdf/
# into the package, so editing a URDF reinstalls).
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.ffct-installed
EXTRAS ?= test,dev
OUT    ?= reproduction
# The editable install maps module names to files when it is made, so adding or
# removing a module needs a reinstall: the stamp depends on the list of modules.
MODULES := $(VENV)/.ffct-modules
_ := $(shell mkdir -p $(VENV) && find ffct -name '*.py' | LC_ALL=C sort > $(MODULES).new \
       && (cmp -s $(MODULES).new $(MODULES) || mv $(MODULES).new $(MODULES)); rm -f $(MODULES).new)

.PHONY: run test lint bench clean venv wheel-test docs

$(STAMP): pyproject.toml CMakeLists.txt $(wildcard cmake/*) $(wildcard src/native/*) $(wildcard urdf/*.urdf) $(MODULES)
	@test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[$(EXTRAS)]'
	@touch $(STAMP)

venv: $(STAMP)

# the report shows the benchmark results committed in benchmarks/results (make bench)
run: $(STAMP)
	$(BIN)/ffct reproduce --out $(OUT) --bench-results benchmarks/results

test: $(STAMP)
	$(BIN)/python -m pytest -q

# one BLAS thread: the baselines' numpy solves must not spin a second thread on 2 cores
bench: $(STAMP)
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(BIN)/ffct bench --out benchmarks/results
	OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 $(BIN)/python benchmarks/bench_loop.py \
		--out benchmarks/results/loop.json

# the wheel, installed in a fresh virtual environment outside the checkout (.ci/wheel-test)
wheel-test: $(STAMP)
	PYTHON=$(BIN)/python bash .ci/wheel-test

# the documentation site (MkDocs + mkdocstrings), warnings are errors: site/index.html.
# Its own environment with the docs extra and ffct's own dependencies only, not the test
# stack; mkdocstrings reads the sources, so ffct is installed without the compiled step.
DOCS_VENV  ?= .venv-docs
DOCS_STAMP := $(DOCS_VENV)/.ffct-docs-installed
$(DOCS_STAMP): pyproject.toml
	@test -x $(DOCS_VENV)/bin/python || $(PYTHON) -m venv $(DOCS_VENV)
	$(DOCS_VENV)/bin/python -m pip install --quiet --upgrade pip
	$(DOCS_VENV)/bin/python -m pip install --quiet -e '.[docs]' \
	    --config-settings=cmake.define.FFCT_NATIVE=OFF
	@touch $(DOCS_STAMP)

docs: $(DOCS_STAMP)
	NO_MKDOCS_2_WARNING=1 $(DOCS_VENV)/bin/mkdocs build --strict --site-dir site

lint: $(STAMP)
	$(BIN)/ruff check ffct tests benchmarks urdf examples docs/_griffe

clean:
	rm -rf $(VENV) $(DOCS_VENV) build *.egg-info .pytest_cache .ruff_cache .hypothesis
