# The README's two commands: `make demo` and `make test`. Both set up .venv first and are
# idempotent: the install step reruns only when pyproject.toml or requirements.lock change.
SHELL := /bin/bash
PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.rs2v-installed
SYSSTAMP := $(VENV)/.rs2v-system
PYTEST_ARGS ?= -n 2
DEMO_DIR ?= demo-output

.PHONY: setup demo test lint typecheck bench fidelity pretrained lock clean

setup: $(STAMP) $(SYSSTAMP)

$(STAMP): pyproject.toml requirements.lock
	@$(PYTHON) -c 'import sys; assert sys.version_info[:2] == (3, 11), f"Python 3.11 is required, found {sys.version.split()[0]} at {sys.executable}"'
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q "pip==26.3"
	$(PY) -m pip install -q -r requirements.lock
	$(PY) -m pip install -q --no-deps --no-build-isolation -e .
	@# An editable install compiles nothing: compile the package's bytecode now, as a wheel
	@# install does, so that commands do not compile it again where PYTHONDONTWRITEBYTECODE is set.
	$(PY) -m compileall -q src/roadscene2vec
	@touch $(STAMP)

$(SYSSTAMP): scripts/system-deps.sh
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	bash scripts/system-deps.sh
	@touch $(SYSSTAMP)

demo: setup
	$(VENV)/bin/rs2v demo --out $(DEMO_DIR)

# pytest exits 5 when it collected no test: that is a failure here, not a pass.
test: setup
	@set +e; $(PY) -m pytest $(PYTEST_ARGS); rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "error: pytest collected no tests" >&2; exit 1; fi; exit $$rc

lint: setup
	$(VENV)/bin/ruff check src tests benchmarks

# Files and settings: [tool.mypy] in pyproject.toml.
typecheck: setup
	$(VENV)/bin/mypy

bench: setup
	@for script in benchmarks/*.py; do echo "== $$script"; $(PY) $$script || exit 1; done

# The README's fidelity table: trains a detector (about an hour on 2 cores), then compares.
fidelity: setup
	bash scripts/fidelity-highway.sh fidelity-run

# The shipped pretrained models (src/roadscene2vec/pretrained/models/): the MRGCN cells on the
# 1043-clip sets of the paper configs (5 splits each: the model cards' error bars), split 0's
# selected checkpoint. Deterministic from the configs' seeds; about 1 h on 2 cores.
PRETRAINED_DIR ?= runs/pretrained
pretrained: setup
	$(VENV)/bin/rs2v experiment -c configs/experiments/paper-risk.yaml -o $(PRETRAINED_DIR)/risk --workers 2 --cells 'risk/syn-1043/risk-path/mrgcn'
	$(VENV)/bin/rs2v experiment -c configs/experiments/paper-collision.yaml -o $(PRETRAINED_DIR)/collision --workers 2 --cells 'collision/syn-1043/risk/mrgcn'
	$(PY) scripts/make_pretrained.py risk-mrgcn=$(PRETRAINED_DIR)/risk:risk/syn-1043/risk-path/mrgcn collision-mrgcn=$(PRETRAINED_DIR)/collision:collision/syn-1043/risk/mrgcn

lock:
	$(PY) -m pip freeze --exclude-editable | grep -v '^roadscene2vec' > requirements.lock.new
	@{ echo '# Full pinned environment (pip freeze of a working venv). Regenerate with `make lock`.'; cat requirements.lock.new; } > requirements.lock && rm requirements.lock.new

clean:
	rm -rf $(VENV) $(DEMO_DIR) .pytest_cache .ruff_cache
