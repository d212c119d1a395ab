# Two commands on a fresh machine: `make demo` (the paper's example) and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
OUT ?= out
SEED ?= 0

.PHONY: demo test lint bench install browser clean clean-cache

$(BIN)/swashplate: pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[dev]'
	@touch $(BIN)/swashplate

install: $(BIN)/swashplate

# The paper's reproduction on the embedded defaults: every figure (PNG, SVG, CSV), summary.json, report.html.
demo: install
	$(BIN)/swashplate reproduce --out $(OUT) --seed $(SEED)

# Debian's chromium, for the test that opens the report in a real browser (installed when we can: root + apt).
browser:
	@command -v chromium >/dev/null 2>&1 || { [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1 && \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; } || \
	  echo "note: chromium not installed; the report's browser test will be skipped outside CI"

# Both tiers (the fast unit tests and the slow whole-system runs, marked slow) in one run on 2 worker processes;
# tests sharing one simulation are kept in one worker (xdist_group). `-m "not slow"` gives the fast tier alone.
test: install browser
	$(BIN)/ruff check src tests benchmarks scripts
	$(BIN)/python -m pytest -q -n 2 --dist loadgroup --durations=25

# The default solver against LSODA (and a pure-Python RHS) on pump / mechanism / both / + compensation, and
# reproduce against its LSODA path, measured in the same run; then the PSO benchmark.
bench: install
	$(BIN)/python benchmarks/bench_solvers.py --reproduce
	$(BIN)/python benchmarks/bench_pso.py

# Every cache file: numba's beside the sources and the generated modules under $SWASHPLATE_CACHE_DIR. Never needed
# for correctness (an edit recompiles what depends on it: swashplate/compile/cache.py), only to reclaim the space.
clean-cache:
	find src -name '*.nbi' -delete -o -name '*.nbc' -delete
	rm -rf $${SWASHPLATE_CACHE_DIR:-$${XDG_CACHE_HOME:-$$HOME/.cache}/swashplate}

clean: clean-cache
	rm -rf $(OUT) .pytest_cache
