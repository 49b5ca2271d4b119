# Two commands do everything on a fresh machine:
#   make demo   builds the package into .venv and runs the demo
#   make test   builds and runs every test (cargo and pytest)

VENV ?= .venv
PY := $(VENV)/bin/python
export CARGO_TARGET_DIR ?= $(CURDIR)/target

.PHONY: demo test develop cargo-test cargo-test-rerun pytest lint bench clean rllib-test

$(VENV)/.installed: requirements-dev.txt
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r requirements-dev.txt
	touch $@

develop: $(VENV)/.installed
	VIRTUAL_ENV=$(CURDIR)/$(VENV) $(VENV)/bin/maturin develop --release -q

DEMO_SCENARIOS := smooth helix lines spiral

demo: develop
	$(PY) -m rotorgym table
	mkdir -p demo
	for s in $(DEMO_SCENARIOS); do \
		$(PY) -m rotorgym fly --controller nmpc --scenario $$s --rrd demo/$$s.rrd || exit 1; \
	done
	@echo
	@echo "Recordings of the four scenarios are in demo/. To view one:"
	@echo "  pip install rerun-sdk==0.36.3 && rerun demo/helix.rrd"
	@echo "(or, with this repository's venv: $(VENV)/bin/rerun demo/helix.rrd)"

cargo-test:
	cargo test --release

# The rerun recorder's own tests (after `develop`, which has built the rerun crate).
cargo-test-rerun: develop
	cargo test --release --features rerun --lib log::

pytest: develop
	CI=1 RERUN_ANALYTICS=false $(PY) -m pytest -q

test: cargo-test cargo-test-rerun pytest

lint:
	cargo fmt --all -- --check
	cargo clippy --all-targets -- -D warnings
	cargo clippy --all-targets --features python -- -D warnings
	cargo clippy --all-targets --features python,rerun -- -D warnings

bench: develop
	cargo bench
	$(PY) benchmarks/throughput.py
	$(PY) benchmarks/rerun_cost.py

# RLlib (Ray 2.61 pins gymnasium 1.2.2) in its own venv, outside the clone; a one-time
# download of about 3.2 GB (PyTorch's CUDA wheels are the only Linux build on PyPI).
RLLIB_VENV ?= /var/tmp/rotorgym-rllib-venv
RLLIB_WHEELS := $(CARGO_TARGET_DIR)/wheels-rllib

$(RLLIB_VENV)/.installed: requirements-rllib.txt
	python3 -m venv $(RLLIB_VENV)
	$(RLLIB_VENV)/bin/pip install -q -r requirements-rllib.txt
	touch $@

rllib-test: $(VENV)/.installed $(RLLIB_VENV)/.installed
	rm -rf $(RLLIB_WHEELS)
	$(VENV)/bin/maturin build --release -q -o $(RLLIB_WHEELS)
	$(RLLIB_VENV)/bin/pip install -q --no-deps --force-reinstall $(RLLIB_WHEELS)/rotorgym-*.whl
	CI=1 RAY_USAGE_STATS_ENABLED=0 $(RLLIB_VENV)/bin/python -m pytest -q tests/rllib

clean:
	rm -rf $(VENV)
