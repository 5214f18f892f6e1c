# One entry point for users and CI.
#   make run    install everything (venv, Rust extension) and run the main job (2 processes)
#   make test   install everything and run every test (cargo, pytest, stub check, lint, mypy)
# The virtual environment lives outside the checkout so that a fresh clone (CI) reuses it
# instead of downloading torch again; set ALTR_VENV to put it elsewhere.

ALTR_VENV ?= $(HOME)/.cache/altr/venv
PY := $(ALTR_VENV)/bin/python
REQ_HASH := $(shell sha256sum requirements.txt | cut -c1-16)
STAMP := $(ALTR_VENV)/.altr-requirements-$(REQ_HASH)

.PHONY: setup develop run test test-rust test-python lint bench fuzz

# The stamp's name carries requirements.txt's hash, so it needs no prerequisite: a fresh clone
# (whose requirements.txt is newer than any stamp) reuses the venv unless the pins changed.
$(STAMP):
	test -x $(PY) || python3 -m venv $(ALTR_VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.txt
	rm -f $(ALTR_VENV)/.altr-requirements-*
	touch $(STAMP)

setup: $(STAMP) develop

develop: $(STAMP)
	cd $(CURDIR) && VIRTUAL_ENV=$(ALTR_VENV) $(ALTR_VENV)/bin/maturin develop --release --quiet

# Two processes share the run cache, one single-threaded run per core (a 2-core machine).
run: setup
	$(PY) -m altr.reproduce --jobs 2

test: setup test-rust test-python lint

test-rust:
	cargo fmt --all --check
	cargo clippy --quiet --workspace --all-targets -- -D warnings
	cargo test --release --quiet -p altr-core

# Most tests train on one thread, so TEST_WORKERS processes (pytest-xdist, whole files per
# worker so that a file's fixtures are built once) keep the 2 cores busy.
TEST_WORKERS ?= 2

test-python:
	$(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadfile
	$(PY) -m mypy.stubtest altr_core._native

lint:
	$(ALTR_VENV)/bin/ruff check altr tests paper_tables
	$(PY) -m mypy altr paper_tables

bench: setup
	$(PY) -m altr.bench core

# Fuzzes the parsers of user files (rust/fuzz/, cargo-fuzz), FUZZ_SECONDS per target; not part
# of `make test`. cargo fuzz needs nightly features: RUSTC_BOOTSTRAP=1 unlocks them on stable.
# Crashes land in rust/fuzz/artifacts/<target>/; keep each as a regression input in
# rust/altr-core/tests/fuzz_regressions/ once the parser refuses it.
FUZZ_SECONDS ?= 120
FUZZ_TARGETS := connectivity world_load

fuzz:
	command -v cargo-fuzz >/dev/null || cargo install --locked cargo-fuzz
	for target in $(FUZZ_TARGETS); do \
		mkdir -p rust/fuzz/corpus/$$target rust/fuzz/seeds/$$target && \
		RUSTC_BOOTSTRAP=1 cargo fuzz run --fuzz-dir rust/fuzz -O $$target \
			rust/fuzz/corpus/$$target rust/fuzz/seeds/$$target -- \
			-max_total_time=$(FUZZ_SECONDS) -max_len=16384 -timeout=10 -rss_limit_mb=2048 \
			|| exit 1; \
	done
