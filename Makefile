# Two entry points that work on a fresh machine: `make run` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
OUT ?= out

.PHONY: setup system run quick docs test lint format bench clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[dev,docs,cvxpy]"
	touch $(STAMP)

# Debian's chromium for the viewer's browser test and ffmpeg for MP4 animations, installed
# through apt-get when missing (CI runs as root); without them those tests are skipped.
system:
	@if [ ! -x /usr/bin/chromium ] || ! command -v ffmpeg >/dev/null; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium ffmpeg) \
	      || echo "note: apt-get could not install chromium and ffmpeg; their tests are skipped"; \
	  else \
	    echo "note: chromium or ffmpeg is missing and cannot be installed here (needs root and apt-get)"; \
	  fi; \
	fi

setup: $(STAMP) system

run: $(STAMP)
	$(BIN)/uavcharge reproduce --out $(OUT)/reproduce
	$(BIN)/uavcharge run --preset paper --out $(OUT)/paper --view --force

# A first look in well under a minute: the experiments of Sec. IV on 2 seeds, short horizons.
quick: $(STAMP)
	$(BIN)/uavcharge reproduce --quick --out $(OUT)/quick

# The documentation site into site/: warnings are errors (a broken link or reference fails).
# Not --quiet: it hides the warnings from --strict, which then passes.
docs: $(STAMP)
	NO_MKDOCS_2_WARNING=1 $(BIN)/mkdocs build --strict

test: setup
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(MAKE) docs
	$(BIN)/pytest

lint: $(STAMP)
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .

bench: $(STAMP)
	$(BIN)/python -m benchmarks.run

clean:
	rm -rf $(VENV) $(OUT) site .pytest_cache .ruff_cache
