# The two commands of this project:
#   make        create the pinned environment and build the HTML book (every chapter executed)
#   make test   the whole test suite (unit tests, doctests, chapter tests, HTML build, browser check)
# See README.md for the rest.

SHELL   := /bin/bash
PYTHON  ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.lock-stamp
BOOK    := book
HTML    := $(BOOK)/_build/html
JB      := $(BIN)/jupyter-book

.PHONY: all env lock html status-page ledger-page chapter test unit check-html check-generated generate bench mutation clean distclean chromium reproduce-slow

all: html

# --- environment ------------------------------------------------------------
# The venv is rebuilt from scratch whenever environment.lock changes
# (the stamp is older than the lock), so it never drifts from the lock.
env: $(STAMP)

$(STAMP): environment.lock pyproject.toml
	@$(PYTHON) -c 'import sys; v = sys.version_info[:2]; sys.exit(0 if v == (3, 11) else \
	    f"environment.lock is for Python 3.11; $(PYTHON) is {v[0]}.{v[1]} (set PYTHON=python3.11)")'
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --require-hashes -r environment.lock \
	    2> >(grep -v "is ignored: it is neither a file nor a directory" >&2)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e . \
	    2> >(grep -v "is ignored: it is neither a file nor a directory" >&2)
	$(BIN)/python -m ipykernel install --sys-prefix --name python3 >/dev/null
	touch $(STAMP)

# Regenerate the lock from the human-edited requirements.in (needs the registry).
lock:
	$(PYTHON) -m venv .lock-venv
	.lock-venv/bin/python -m pip install --quiet pip-tools
	.lock-venv/bin/pip-compile --quiet --generate-hashes --allow-unsafe --strip-extras \
	    --output-file environment.lock requirements.in
	rm -rf .lock-venv

# --- the book ----------------------------------------------------------------
# -n -W --keep-going: any Sphinx warning (and so any cell error) fails the build.
# Execution is cached (jupyter-cache), so only edited chapters are re-executed.
# jupyter-cache keys a chapter on its own code cells only; a change in lib/ or data/
# must re-execute every chapter, so the cache is dropped when their hash changes. The hash is taken
# once, when make starts (:=), so the stamp written after the build names what the build executed.
LIBHASH := $(shell find lib data -type f \( -name '*.py' -o -name '*.json' -o -name '*.npz' \) \
            -not -path '*/__pycache__/*' | LC_ALL=C sort | xargs cat | sha256sum | cut -c1-16)
CACHE   := $(BOOK)/_build/.jupyter_cache
# Notebooks executed at once ahead of Sphinx (tools/execute_book.py: the chapters of _toc.yml that
# the cache lacks, longest first, into the same jupyter-cache; Sphinx then executes nothing).
JOBS    ?= 2

html: env status-page ledger-page
	@mkdir -p $(BOOK)/_build
	@if [ "$$(cat $(BOOK)/_build/.lib-hash 2>/dev/null)" != "$(LIBHASH)" ]; then \
	    echo "lib/ or data/ changed: dropping the execution cache and the doctrees (so Sphinx re-reads, and re-executes, every chapter)"; rm -rf $(CACHE) $(BOOK)/_build/.doctrees; fi
	$(BIN)/python tools/execute_book.py --jobs $(JOBS) --cache $(CACHE)
	$(JB) build $(BOOK) -n -W --keep-going
	@echo "$(LIBHASH)" > $(BOOK)/_build/.lib-hash
	@echo "The book is at $(abspath $(HTML))/index.html"

# The status page is generated from the registry at every build.
status-page: env
	$(BIN)/python -m rollingrobots status --output $(BOOK)/status.md

# The ledger page (a verdict for every numbered item) is generated from data/ledger/ at every build.
ledger-page: env
	$(BIN)/python -m rollingrobots ledger --myst --output $(BOOK)/ledger.md

# Re-execute and rebuild one chapter, e.g. make chapter CHAPTER=book/chapters/ohsawa_kinematics.md
# (the rest of the book comes from the cache, so cross-references to other chapters resolve).
chapter: env
	@test -n "$(CHAPTER)" || { echo "usage: make chapter CHAPTER=book/chapters/NAME.md"; exit 2; }
	$(BIN)/python tools/uncache_chapter.py $(CACHE) $(CHAPTER)
	touch $(CHAPTER)  # so Sphinx re-reads it
	$(MAKE) --no-print-directory html
	@echo "The chapter is at $(abspath $(HTML))/$(patsubst $(BOOK)/%.md,%,$(CHAPTER)).html"

# --- tests -------------------------------------------------------------------
# The book is built first: the suite checks the built HTML (and the chapters' key numbers in the
# executed notebooks the build left, see tests/test_chapters.py), then the browser opens every page.
test: html unit check-html
	@echo "make test: all checks passed"

unit: env
	ROLLINGROBOTS_FAST=1 ROLLINGROBOTS_LIBHASH=$(LIBHASH) MPLBACKEND=Agg $(BIN)/python -m pytest -m "not slow"

test-slow: env
	$(BIN)/python -m pytest -m slow

# The ball's obstacle maneuver (Fig. 3.3) from nothing, both obstacle functions; rewrites the stored
# warm start data/pr_ball_obstacles_warm.npz that the book and the tests start from.
reproduce-slow: env
	$(BIN)/python -m rollingrobots.ball.ball_maneuver --store

chromium:
	@command -v chromium >/dev/null || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; }

check-html: env chromium
	$(BIN)/python tools/check_html.py $(HTML)

# --- generated code ----------------------------------------------------------
generate: env
	$(BIN)/python -m rollingrobots.generate

check-generated: env
	$(BIN)/python -m rollingrobots.generate --check

# --- benchmarks --------------------------------------------------------------
bench: env
	$(BIN)/python tools/bench.py --out data/benchmarks/bench.json

# --- mutation testing (not part of make test) -----------------------------------
# mutmut over the numerical core ([mutmut] in setup.cfg), niced, one worker; incremental
# (results kept in build/mutation/). MODULES narrows it, e.g. make mutation MODULES="so3 liegroup".
# Writes the per-module scores to data/benchmarks/mutation.json (shown by the benchmarks chapter).
mutation: env
	$(BIN)/python tools/mutation.py run $(MODULES)
	$(BIN)/python tools/mutation.py report

clean:
	rm -rf $(BOOK)/_build
distclean: clean
	rm -rf $(VENV)
