# Two commands on a fresh machine: `make demo` (the paper's example) and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
OUT ?= out

.PHONY: demo test lint bench install clean

$(BIN)/swashplate: pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[dev]'
	@touch $(BIN)/swashplate

install: $(BIN)/swashplate

demo: install
	$(BIN)/swashplate step --target-deg 18 --from-deg 0 --out $(OUT)/step

test: install
	$(BIN)/ruff check src tests benchmarks scripts
	$(BIN)/python -m pytest -q

bench: install
	$(BIN)/python benchmarks/bench_step.py

clean:
	rm -rf $(OUT) .pytest_cache
