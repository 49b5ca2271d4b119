# Two commands do everything on a fresh machine:
#   make demo   builds the package into .venv and runs the demo
#   make test   builds and runs every test (cargo and pytest)

VENV ?= .venv
PY := $(VENV)/bin/python
export CARGO_TARGET_DIR ?= $(CURDIR)/target

.PHONY: demo test develop cargo-test pytest lint bench clean

$(VENV)/.installed: requirements-dev.txt
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r requirements-dev.txt
	touch $@

develop: $(VENV)/.installed
	VIRTUAL_ENV=$(CURDIR)/$(VENV) $(VENV)/bin/maturin develop --release -q

demo: develop
	$(PY) -m rotorgym table

cargo-test:
	cargo test --release

pytest: develop
	$(PY) -m pytest -q

test: cargo-test pytest

lint:
	cargo fmt --all -- --check
	cargo clippy --all-targets -- -D warnings
	cargo clippy --all-targets --features python -- -D warnings

bench: develop
	cargo bench
	$(PY) benchmarks/throughput.py

clean:
	rm -rf $(VENV)
