# Two commands do everything on a fresh machine:
#   make demo   builds the package into .venv and runs the demo
#   make test   builds and runs every test (cargo and pytest)

VENV ?= .venv
PY := $(VENV)/bin/python
export CARGO_TARGET_DIR ?= $(CURDIR)/target

.PHONY: demo test develop cargo-test cargo-test-rerun pytest lint bench clean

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

clean:
	rm -rf $(VENV)
