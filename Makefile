# Two commands on a fresh machine:
#   make demo   creates .venv, installs scara, prints the DH table, FK of the report's
#               data 1 and both IK branches
#   make test   creates .venv if missing, installs scara with its test extras, runs
#               the whole suite
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
PIP := $(BIN)/python -m pip install --quiet --disable-pip-version-check

.PHONY: demo test install install-test urdf clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(VENV)/.installed-base: pyproject.toml | $(BIN)/python
	$(PIP) -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(PIP) -e '.[test]'
	touch $@ $(VENV)/.installed-base

install: $(VENV)/.installed-base
install-test: $(VENV)/.installed-test

demo: install
	@echo "== scara info   (report Table 2 and Table 1)"
	@$(BIN)/scara info
	@echo
	@echo "== scara fk 1.4193 0.2916 0.1978 419.5398   (report Table 3, data 1)"
	@$(BIN)/scara fk 1.4193 0.2916 0.1978 419.5398
	@echo
	@echo "== scara ik -4.4469 494.7289 -361.5398 1.9087   (report Table 4, data 1)"
	@$(BIN)/scara ik -4.4469 494.7289 -361.5398 1.9087

test: install-test
	$(BIN)/python -m pytest

urdf: install
	$(BIN)/scara urdf --out urdf/scara.urdf

clean:
	rm -rf $(VENV) .pytest_cache .hypothesis build *.egg-info
	find . -name __pycache__ -type d -prune -exec rm -rf {} +

# scara verify: every cross-check of the project in one table (issue 4)
.PHONY: verify
verify: install
	$(BIN)/scara verify
