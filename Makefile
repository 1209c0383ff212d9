# The two commands of this project:
#   make        create the pinned environment and build the HTML book (every chapter executed)
#   make test   the whole test suite (unit tests, doctests, chapter tests, HTML and PDF builds, browser check)
# See README.md for the rest.

SHELL   := /bin/bash
PYTHON  ?= python3
VENV    := .venv
BIN     := $(VENV)/bin
STAMP   := $(VENV)/.lock-stamp
BOOK    := book
HTML    := $(BOOK)/_build/html
# Matplotlib's font cache lives with the environment: the user-wide one may have been written by
# another checkout's matplotlib and lack this one's fonts (every figure then prints findfont
# warnings into the chapters' outputs).
export MPLCONFIGDIR := $(CURDIR)/$(VENV)/matplotlib
# Python writes each module's bytecode at its first import and reads it after; with
# PYTHONDONTWRITEBYTECODE set (some machines set it) every process -- each chapter's kernel, each
# test worker, each CLI call of the tests -- compiles SymPy, SciPy, Matplotlib and CasADi's Python
# from source again: 17 s against 5 s for one `import` of them, measured on this project's machine.
# The bytecode goes to __pycache__ folders of the environment and of lib/ (ignored by git and by
# LIBHASH).
unexport PYTHONDONTWRITEBYTECODE
# One BLAS thread a process: the build runs JOBS kernels at once and the unit suite UNIT_WORKERS
# workers, a core each; OpenBLAS's own threads on top spin against each other (one reduced-Hessian
# call of Example 6.3: 8.8 s CPU with the default threads, 0.33 s with one, on this project's
# 2-core machine under load). Set them in the environment to override. The key numbers' bounds
# cover both (make test-portable's blas-1-thread configuration against the default threads).
export OPENBLAS_NUM_THREADS ?= 1
export OMP_NUM_THREADS ?= 1
export MKL_NUM_THREADS ?= 1
JB      := $(BIN)/jupyter-book

.PHONY: all env lock html status-page ledger-page chapter test unit check-html check-generated generate bench bench-chapters profile mutation clean distclean chromium reproduce-slow pdf pdf-after-html tex lab api-page test-portable

all: html

# --- environment ------------------------------------------------------------
# The venv is rebuilt from scratch whenever environment.lock changes
# (the stamp is older than the lock), so it never drifts from the lock. --no-compile: Python
# writes the bytecode of a module when it is first imported (see PYTHONDONTWRITEBYTECODE above),
# not of every installed file.  tools/no_rfc3987_syntax.pth goes into its site-packages: jsonschema's
# optional IRI validator costs 2.6 s at every import of nbformat, for nothing the build validates
# (the file says why).
env: $(STAMP)

# uv (pinned in environment.lock with its hashes; pip installs it alone) installs the lock: the
# same wheels, checked against the same hashes, in seconds instead of pip's minute.  --no-deps:
# the lock is the whole environment.  unsafe-best-match: the lock names this machine's extra
# indexes (pip-compile writes them in), and uv by default takes a package only from the first
# index that has it; with every wheel's hash pinned, no index can substitute another file.
# Bytecode is written at first import, as with pip's --no-compile (see PYTHONDONTWRITEBYTECODE).
UV_INSTALL = $(BIN)/uv pip install --quiet --python $(BIN)/python --no-deps --index-strategy unsafe-best-match

$(STAMP): environment.lock pyproject.toml tools/no_rfc3987_syntax.pth
	@$(PYTHON) -c 'import sys; v = sys.version_info[:2]; sys.exit(0 if v == (3, 11) else \
	    f"environment.lock is for Python 3.11; $(PYTHON) is {v[0]}.{v[1]} (set PYTHON=python3.11)")'
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	awk '/^uv==/ {p = 1; print; next} p && /^[^ ]/ {p = 0} p' environment.lock > $(VENV)/uv-requirement.txt
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-deps --no-compile --require-hashes -r $(VENV)/uv-requirement.txt \
	    2> >(grep -v "is ignored: it is neither a file nor a directory" >&2)
	$(UV_INSTALL) --require-hashes -r environment.lock
	$(UV_INSTALL) --no-build-isolation -e .
	$(BIN)/python -m ipykernel install --sys-prefix --name python3 >/dev/null
	cp tools/no_rfc3987_syntax.pth "$$($(BIN)/python -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')/"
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
# environment.lock comes last: notebooks executed in an older environment must not pass for current.
# tools/execute_chapter.py's lib_hash() is the same hash (tests/test_lib_hash.py compares the two).
LIBHASH := $(shell { find lib data -type f \( -name '*.py' -o -name '*.json' -o -name '*.npz' \) \
            -not -path '*/__pycache__/*' | LC_ALL=C sort; echo environment.lock; } | xargs cat \
            | sha256sum | cut -c1-16)
CACHE   := $(BOOK)/_build/.jupyter_cache
# Notebooks executed at once ahead of Sphinx (tools/execute_book.py: the chapters of _toc.yml that
# the cache lacks, longest first, into the same jupyter-cache; Sphinx then executes nothing).
# One kernel per core (nproc; 2 where it is missing), so a reader with more cores gains.
JOBS    ?= $(shell nproc 2>/dev/null || echo 2)

# jupyter-book's own CLI (the HTML build and Sphinx's LaTeX build), whose process ends (os._exit,
# with the CLI's exit status, its output flushed) as soon as the CLI calls sys.exit: Python would
# otherwise spend its shutdown freeing the whole book's doctrees object by object, 15 s CPU (37 s
# wall under load; no Python frame runs then) after every file of the build is written and closed.
JB_QUICK_EXIT := $(BIN)/python -c 'import os, sys; from jupyter_book.cli.main import main; \
    sys.exit = lambda code=0: (sys.stdout.flush(), print(code, file=sys.stderr) if isinstance(code, str) else None, \
    sys.stderr.flush(), os._exit(code if isinstance(code, int) else int(code is not None))); main()'

# `make html` does nothing when nothing the book is built from changed since its last build: its
# stamp (in the HTML folder, so that deleting the folder rebuilds) is newer than every file under
# book/ (but _build), lib/, data/ and tools/, the environment's own stamp, environment.lock,
# pyproject.toml and this Makefile.  `make test` after `make` then goes straight to the PDF, the
# browser check and the unit suite: Sphinx, AutoAPI and the three generated pages took 29 s to
# rebuild an unchanged book on this project's machine.  (The generated pages are written inside
# the recipe, before the stamp, so they never look newer than it.)
HTML_STAMP  := $(HTML)/.build-stamp
HTML_INPUTS := $(shell find $(BOOK) lib data tools -path $(BOOK)/_build -prune -o -name __pycache__ -prune \
                 -o -type f -print 2>/dev/null) environment.lock pyproject.toml Makefile

html: $(HTML_STAMP)
	@echo "The book is at $(abspath $(HTML))/index.html"

$(HTML_STAMP): $(STAMP) $(HTML_INPUTS)
	@$(MAKE) --no-print-directory status-page ledger-page api-page
	@mkdir -p $(BOOK)/_build
	@if [ "$$(cat $(BOOK)/_build/.lib-hash 2>/dev/null)" != "$(LIBHASH)" ]; then \
	    echo "lib/ or data/ changed: dropping the execution cache and the doctrees (so Sphinx re-reads, and re-executes, every chapter)"; rm -rf $(CACHE) $(BOOK)/_build/.doctrees; fi
	@$(BIN)/python -c "import matplotlib.font_manager"   # the font cache, before any kernel needs it
	$(BIN)/python tools/execute_book.py --jobs $(JOBS) --cache $(CACHE)
	$(JB_QUICK_EXIT) build $(BOOK) -n -W --keep-going
	$(BIN)/python tools/execute_book.py --write-executed --cache $(CACHE)
	@echo "$(LIBHASH)" > $(BOOK)/_build/.lib-hash
	@touch $@

# The status page is generated from the registry at every build.
status-page: env
	$(BIN)/python -m rollingrobots status --output $(BOOK)/status.md

# The API reference appendix: one section per public module of lib/rollingrobots (found on disk).
api-page: env
	$(BIN)/python tools/api_page.py --output $(BOOK)/api.md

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
# The book is built first, HTML and PDF: the suite checks them (and the chapters' key numbers in the
# executed notebooks the build left, see tests/test_chapters.py), then the browser opens every page.
# After the HTML, the PDF (LaTeX, one core) and the browser check (chromium) run side by side;
# then pytest, which also checks the PDF. (The apt installs come first, one at a time.)
test: html tex chromium
	$(MAKE) --no-print-directory -j2 pdf-after-html check-html
	$(MAKE) --no-print-directory unit REQUIRE_FULL=1 SECOND_CONFIG=1
	@echo "make test: all checks passed"

# REQUIRE_FULL=1 (make test, which has just built every chapter in full mode): a chapter test that
# would fall back to a fast-mode re-execution fails instead (issue 10 item 4; CI=true does the same)
# The suite runs on UNIT_WORKERS processes (pytest-xdist), one test module per worker at a time
# (--dist loadfile: a module's fixtures are built once, its tests run in their order); UNIT_WORKERS=0
# runs it in this process (for pdb, or to time one test alone).
UNIT_WORKERS ?= 2
# SECOND_CONFIG=1 (make test): CI sees a second configuration at no extra cost.  The chapters' key
# numbers come from the build's notebooks (default NumPy); the unit tests recompute theirs with
# NumPy's dispatched SIMD loops switched off (NPY_DISABLE_CPU_FEATURES = every feature group NumPy
# found on this CPU beyond its baseline, e.g. X86_V3 = AVX2/FMA3: tools/portability.py --simd-groups),
# so a claim that holds only at one machine's rounding fails here.  OpenBLAS's kernel choice
# (OPENBLAS_CORETYPE) is left as the machine sets it.
SIMD_OFF = $(if $(filter 1,$(SECOND_CONFIG)),NPY_DISABLE_CPU_FEATURES="$$($(BIN)/python tools/portability.py --simd-groups)")
unit: env
	$(SIMD_OFF) ROLLINGROBOTS_FAST=1 ROLLINGROBOTS_LIBHASH=$(LIBHASH) ROLLINGROBOTS_REQUIRE_FULL=$(REQUIRE_FULL) MPLBACKEND=Agg $(BIN)/python -m pytest -m "not slow" --durations=12 $(if $(filter-out 0,$(UNIT_WORKERS)),-n $(UNIT_WORKERS) --dist loadfile)

# Every chapter of book/_toc.yml re-executed in full mode under four configurations of the kind
# another machine brings (NumPy without its SIMD loops, one BLAS thread, every iterative solve's
# guess moved by 1e-12 and by 3e-12 relative), every key number checked against tests/expected/
# as the chapter tests check it; the spreads go to data/benchmarks/portability.json (the benchmarks
# chapter shows them), the notebooks to build/portability/.  Not part of make test: four full
# executions of the book, about 4 x 8 CPU-minutes of notebooks (one configuration took 7.5 min wall
# on 2 workers on a 2-core machine).  CONFIGS="blas-1-thread" or CHAPTERS="ohsawa_geometry" narrow it.  It runs with the
# machine's default BLAS threads (one per core), so that blas-1-thread is a second configuration.
test-portable: env status-page ledger-page api-page
	env -u OPENBLAS_NUM_THREADS -u OMP_NUM_THREADS -u MKL_NUM_THREADS nice $(BIN)/python tools/portability.py --jobs $(JOBS) $(if $(CONFIGS),--configs $(CONFIGS)) $(if $(CHAPTERS),--chapters $(CHAPTERS))

test-slow: env
	$(BIN)/python -m pytest -m slow

# The ball's obstacle maneuver (Fig. 3.3) from nothing, both obstacle functions; rewrites the stored
# warm start data/pr_ball_obstacles_warm.npz that the book and the tests start from.
reproduce-slow: env
	$(BIN)/python -m rollingrobots.ball.ball_maneuver --store

# --- the PDF edition ----------------------------------------------------------
# Jupyter Book's LaTeX builder (Sphinx -> book.tex, under -n -W like the HTML), then XeLaTeX
# (latexmk). The chapters' outputs come from the execution cache the HTML build filled, so
# nothing is executed twice. The PDF is copied next to the HTML, where the home page links it.
TEXPKGS := texlive-xetex texlive-latex-recommended texlive-latex-extra texlive-fonts-recommended \
           latexmk tex-gyre fonts-freefont-otf lmodern poppler-utils
PDF     := $(BOOK)/_build/latex/book.pdf

pdf: html
	$(MAKE) --no-print-directory pdf-after-html

# the PDF of the HTML just built (its execution cache and doctrees): `make pdf` and `make test`.
# What `jupyter-book build --builder pdflatex` does, in two steps: Sphinx's LaTeX builder (book.tex),
# then `make all-pdf` in its folder (latexmk), while the executed notebooks are written beside it
# (tools/execute_book.py --write-executed: it reads the cache, after Sphinx, which may have
# re-read a chapter and left myst-nb's copy without outputs; latexmk reads only the latex folder).
# LATEXMKOPTS=-xelatex (Sphinx's latex Makefile suggests it "for faster builds"): each xelatex pass
# writes an .xdv and xdvipdfmx makes the PDF once, after the last pass, instead of every pass
# (3 on a clean folder) writing the whole PDF. The same PDF: object by object, it differs from the
# one-PDF-per-pass build only in the creation date, the document ID and the font-subset tags,
# which differ between any two builds. latexmk: 66 s CPU -> 47 s on this machine.
LATEXMK_MODE := -xelatex
pdf-after-html: env tex
	$(JB_QUICK_EXIT) build $(BOOK) --builder latex -n -W --keep-going
	$(BIN)/python tools/execute_book.py --write-executed --cache $(CACHE) & executed=$$!; \
	    LATEXMKOPTS=$(LATEXMK_MODE) $(MAKE) --no-print-directory -C $(BOOK)/_build/latex all-pdf; latex=$$?; \
	    wait $$executed; written=$$?; \
	    [ $$latex = 0 ] || echo "latexmk failed (book/_build/latex/book.log)"; \
	    [ $$latex = 0 ] && [ $$written = 0 ]
	@test -s $(PDF) || { echo "no $(PDF)"; exit 1; }
	cp $(PDF) $(HTML)/book.pdf
	@echo "The PDF is at $(abspath $(PDF)) ($$(pdfinfo $(PDF) | awk '/^Pages:/ {print $$2}') pages)"

# Debian's TeX, installed once when missing (as chromium below).
tex:
	@command -v xelatex >/dev/null && command -v latexmk >/dev/null && command -v pdftotext >/dev/null \
	    && fc-list | grep -q FreeSerif || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive \
	    apt-get install -y -qq --no-install-recommends $(TEXPKGS) >/dev/null; }

# --- chapters as live notebooks --------------------------------------------------
# JupyterLab on the project's kernel; jupytext opens every chapter's .md as a notebook
# (tools/lab/overrides.json makes jupytext's notebook the default viewer of Markdown files).
# nothing from the network: no update check, no news feed, no extension manager (PyPI)
LAB_OFFLINE  := --LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate --LabApp.news_url=None \
                --LabApp.extension_manager=readonly --LabApp.app_settings_dir=$(abspath tools/lab)
lab: env
	ROLLINGROBOTS_FAST=0 $(BIN)/jupyter lab --ServerApp.root_dir=$(BOOK) --ServerApp.ip=127.0.0.1 \
	    --LabApp.default_url=/lab/tree/chapters/ohsawa_kinematics.md $(LAB_OFFLINE) \
	    $$([ "$$(id -u)" = 0 ] && echo --allow-root)

chromium:
	@command -v chromium >/dev/null || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium; }

check-html: env chromium
	$(BIN)/python tools/check_html.py --fail-wide-math $(HTML)

# --- generated code ----------------------------------------------------------
generate: env
	$(BIN)/python -m rollingrobots.generate

check-generated: env
	$(BIN)/python -m rollingrobots.generate --check

# --- benchmarks --------------------------------------------------------------
bench: env
	$(BIN)/python tools/bench.py --out data/benchmarks/bench.json

# A build's kernel seconds per chapter under a label: `make bench-chapters LABEL=after` after
# `make html` on a fresh clone of an idle machine (data/benchmarks/chapter_seconds.json; the
# benchmarks chapter sets the labels side by side)
bench-chapters: env
	$(BIN)/python tools/chapter_seconds.py --label $(LABEL) --jobs $(JOBS) $(if $(NOTE),--note "$(NOTE)")

# Where each chapter's time goes: `make profile LABEL=before PROFILE="book/chapters/X.md ..."`
# runs them under cProfile and writes their main items to data/benchmarks/profile.json (the
# benchmarks chapter shows them); without PROFILE, every chapter.
LABEL   ?= after
PROFILE ?= $(wildcard $(BOOK)/chapters/*.md)
profile: env
	$(BIN)/python tools/profile_chapter.py $(PROFILE) --label $(LABEL)

# --- mutation testing (not part of make test) -----------------------------------
# Writes the per-module scores to data/benchmarks/mutation.json (shown by the benchmarks chapter).
# Two runners (tools/mutation.py's docstring): RUNNER=direct (the default, the one that finishes on
# this machine) runs a seeded random sample of SAMPLE mutants per module, each against its module's
# own test file(s) only (tools/mutation_common.py OWN_TESTS; a lower bound of mutmut's score), one at a time,
# niced, the modules taking turns; UNTIL=HH:MM (UTC) starts no mutant after that time.
# RUNNER=mutmut runs mutmut itself over [mutmut] in setup.cfg (incremental, results kept in
# build/mutation/; its traced stats pass of the whole selection alone took > 45 min here);
# SAMPLE= (empty) then runs every mutant.  MODULES narrows either, e.g. MODULES="so3 liegroup".
RUNNER ?= direct
SAMPLE ?= 20
SEED ?= 1
UNTIL ?=
mutation: env
ifeq ($(RUNNER),mutmut)
	$(BIN)/python tools/mutation.py run $(if $(SAMPLE),--sample $(SAMPLE) --seed $(SEED)) $(MODULES)
else
	$(BIN)/python tools/mutation.py direct --sample $(or $(SAMPLE),20) --seed $(SEED) $(if $(UNTIL),--until $(UNTIL)) $(MODULES)
endif
	$(BIN)/python tools/mutation.py report

clean:
	rm -rf $(BOOK)/_build
distclean: clean
	rm -rf $(VENV)
