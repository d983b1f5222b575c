# Every target sets itself up: a virtual environment in .venv with the package
# installed in editable mode plus the dev and docs extras.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
JOBS   ?= 2

.PHONY: help venv derive check-generated test demo bench lint docs clean

help:
	@echo "make demo            run the main job on small defaults (figures + summary in demo-out/)"
	@echo "make test            run the test suite"
	@echo "make derive          regenerate generated/ from derive/ (SymPy)"
	@echo "make check-generated fail with a diff if generated/ is stale"
	@echo "make bench           print the flight-engine benchmark table"
	@echo "make lint            ruff (config in pyproject [tool.ruff])"
	@echo "make docs            build the documentation site into docs/_build/html (offline; warnings are errors)"

$(STAMP): pyproject.toml
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	@# setuptools' notice on every editable install ("Editable installation. Please be
	@# careful with folders ...") is silenced; every other warning is shown.
	PYTHONWARNINGS="ignore:Editable installation" $(PY) -m pip install --quiet -e ".[dev,docs]"
	touch $(STAMP)

venv: $(STAMP)

derive: $(STAMP)
	$(PY) -m derive --out generated

# Under two hash seeds: generated/ is fresh and the derivation does not depend on the seed.
check-generated: $(STAMP)
	PYTHONHASHSEED=1 $(PY) -m derive --check generated
	PYTHONHASHSEED=2 $(PY) -m derive --check generated

# The tests marked slow derive generated/ twice, as check-generated does: `pytest tests` runs them.
test: $(STAMP)
	$(PY) -m pytest -q -n $(JOBS) --dist loadfile -m "not slow" tests
	$(PY) -m pytest -q --doctest-modules moth
	$(PY) -m pytest -q --nbmake notebooks

demo: $(STAMP)
	$(PY) scripts/demo.py --out demo-out

bench: $(STAMP)
	$(PY) scripts/bench.py

lint: $(STAMP)
	$(VENV)/bin/ruff check moth derive tests scripts docs

# The API pages, one per command and the notebook copy are generated into docs/ at each
# build (docs/_ext/moth_docs.py; git-ignored); the notebook is executed.
docs: $(STAMP)
	$(PY) -m sphinx -b html -W --keep-going -q docs docs/_build/html
	@echo "open docs/_build/html/index.html"

clean:
	rm -rf $(VENV) demo-out build *.egg-info docs/_build docs/api docs/commands docs/notebooks
