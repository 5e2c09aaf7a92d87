# The menu: `make help` lists every target. Targets that run code build .venv first.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
WORKERS ?= 2

.DEFAULT_GOAL := help
.PHONY: help demo test baseline bench lint paper explore fig-nss fig-cv fig-topology fig-cat variants avoidance environment beyond-language beyond-language-scaled clean \
        view-bench view-screenshot bench-scale scale-study

help:  ## list the targets
	@awk 'BEGIN {FS = ":.*## "} /^[a-zA-Z_.-]+:.*## / {printf "  make %-24s %s\n", $$1, $$2}' $(MAKEFILE_LIST)

$(STAMP): pyproject.toml
	@$(PYTHON) -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else "Python >= 3.11 is needed (set PYTHON=...)")'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[dev]"
	@touch $(STAMP)

.venv: $(STAMP)  ## create the virtual environment, install the project with its dev extra

demo: $(STAMP)  ## run the demo experiment (~1 min), print a summary, draw its figures, animate a run
	$(BIN)/abm run configs/demo.yaml configs/demo_replay.yaml --workers $(WORKERS) --db results/demo.duckdb --replace
	$(BIN)/abm summary results/demo.duckdb
	$(BIN)/abm figures results/demo.duckdb --only nss_end,cv,cvSpread,disco --out results/figures/demo
	$(BIN)/abm render results/demo.duckdb --out results/figures/demo/run.gif --every 10
	@echo "wrote results/demo.duckdb, results/figures/demo/*.png|pdf and results/figures/demo/run.gif"
	@echo "query it: $(BIN)/abm query results/demo.duckdb -e 'SELECT * FROM runs LIMIT 5'"

test: $(STAMP)  ## run the test suite
	$(BIN)/pytest

baseline: $(STAMP)  ## regenerate tests/baseline/ (table digests of seeded runs) after an intended change of results
	$(BIN)/python -m abm.baseline --write

bench: $(STAMP)  ## benchmark the engine: docs/bench/bench.json and docs/performance.md
	$(BIN)/python -m abm.bench

bench-scale: $(STAMP)  ## the scaling study: wall, CPU and memory against N (50..10000) beside a time-stepped numpy peer; docs/performance.md
	$(BIN)/python -m abm.bench_scale

S := results/scale
scale-study: $(STAMP)  ## naming games at N = 50..5000 on the scaled arena (N = 200 on Dask) and on the similar arena, with its contacts (about 2 h on 2 cores, 1 h of it the similar arena at N = 1000), docs/results_scale.md
	$(BIN)/abm run configs/scale/naming_n50.yaml configs/scale/naming_n1000.yaml configs/scale/naming_n5000.yaml --workers $(WORKERS) --db $(S)/scale.duckdb
	$(BIN)/abm run configs/scale/similar_n50.yaml configs/scale/similar_n200.yaml configs/scale/similar_n1000.yaml configs/scale/similar_n5000.yaml configs/scale/contacts_similar.yaml --workers $(WORKERS) --db $(S)/scale.duckdb
	$(BIN)/abm run configs/scale/naming_n200.yaml --dask local --workers $(WORKERS) --db $(S)/scale.duckdb
	$(BIN)/python -m analysis.scale $(S)/scale.duckdb --out docs/results_scale.md --figures docs

view-bench: $(STAMP)  ## the view of a 12000 s run in headless Chromium: HTML size, first frame, fps
	$(BIN)/python -m analysis.view --bench

view-screenshot: $(STAMP)  ## docs/view.png: the view of the demo's replay run, in headless Chromium
	$(BIN)/python -m analysis.view --screenshot docs/view.png

lint: $(STAMP)  ## ruff
	$(BIN)/ruff check abm analysis tests

paper: $(STAMP)  ## the whole paper: every experiment, figure and results/paper/REPORT.md (QUICK=1: 10 seeds each; PROFILE=NAME: results/paper-NAME/)
	$(BIN)/abm paper --workers $(WORKERS) $(if $(QUICK),--quick,--results docs/results$(if $(PROFILE),_$(PROFILE),).md) $(if $(PROFILE),--profile $(PROFILE),)

EXPLORE_DB    := results/explore/explore.duckdb
EXPLORE_SPECS := configs/explore/naming.yaml configs/explore/naming_fit.yaml \
                 configs/explore/interaction.yaml configs/explore/category.yaml
explore: $(STAMP)  ## the fidelity study (configs/explore/, ~8 min on 2 cores): runs, tables, figures, docs/fidelity.md
	$(BIN)/abm explore $(EXPLORE_SPECS) --workers $(WORKERS) --db $(EXPLORE_DB) --out results/explore
	$(BIN)/python -m analysis.fidelity $(EXPLORE_DB) $(EXPLORE_SPECS) --doc docs/fidelity.md \
	    --figures docs/figures/fidelity

AVOIDANCE_DB := results/avoidance/avoidance.duckdb
avoidance: $(STAMP)  ## collision avoidance on and off, avoid_visit resume or end: the claims, the time scales, the topology (configs/explore/avoidance.yaml, ~35 min on 2 cores): docs/results_avoidance.md
	$(BIN)/abm explore configs/explore/avoidance.yaml --workers $(WORKERS) --db $(AVOIDANCE_DB) --out results/avoidance
	$(BIN)/python -m analysis.fidelity $(AVOIDANCE_DB) configs/explore/avoidance.yaml \
	    --doc docs/results_avoidance.md --figures docs/figures/avoidance --made-by "make avoidance" \
	    --title "Collision avoidance: what the paper's obstacle avoidance does to its claims" \
	    --no-profile --crowding

fig-nss: $(STAMP)  ## paper Fig. nss_end: 100 runs each of strong and weak cross-inhibition
	$(BIN)/abm run configs/paper/nss_end.yaml --workers $(WORKERS) --db results/paper/nss_end.duckdb
	$(BIN)/abm figures results/paper/nss_end.duckdb --only nss_end --out results/figures

fig-cv: $(STAMP)  ## paper section 3: 2 games x 2 conditions x 4 P_s x 100 runs, Figs. cv, cvSpread, disco, S1-S3 (~5 min)
	$(BIN)/abm run configs/paper/naming/*.yaml --workers $(WORKERS) --db results/paper/naming.duckdb
	$(BIN)/abm query results/paper/naming.duckdb cv.sql
	$(BIN)/abm figures results/paper/naming.duckdb --only cv,cvSpread,disco,S1,S2,S3 --out results/figures

fig-topology: $(STAMP)  ## paper section 4: locked populations (Fig. neigh, ~1 min); Figs. xChange, S4 from the fig-cv runs
	$(BIN)/abm run configs/paper/neigh.yaml configs/paper/neigh_exploring.yaml --workers $(WORKERS) --db results/paper/neigh.duckdb
	$(BIN)/abm run configs/paper/naming/*.yaml --workers $(WORKERS) --db results/paper/naming.duckdb
	$(BIN)/abm figures results/paper/neigh.duckdb --only neigh --out results/figures
	$(BIN)/abm figures results/paper/naming.duckdb --only xChange,S4 --out results/figures

fig-cat: $(STAMP)  ## paper section 5: category game, 3 r0 x 4 P_s x 100 runs, Figs. catEvo, catBox, S6
	$(BIN)/abm run configs/paper/category/*.yaml --workers $(WORKERS) --db results/paper/category.duckdb
	$(BIN)/abm figures results/paper/category.duckdb --only catEvo,catBox,S6 --out results/figures

environment: $(STAMP)  ## beyond the paper: sources that vanish, appear, deplete; lost messages, failures, missed entries -> docs/results_environment.md (~4 min)
	$(BIN)/abm run configs/environment/*.yaml --workers $(WORKERS) --db results/environment/environment.duckdb
	$(BIN)/python -m analysis.environment results/environment/environment.duckdb --results docs/results_environment.md --figures docs/figures/environment

V := results/variants
variants: $(STAMP)  ## documented model variants of configs/variants/ into results/variants/, with their tables and figures (~10 min)
	$(BIN)/abm run configs/variants/naming_depth.yaml configs/variants/nss_depth.yaml --workers $(WORKERS) --db $(V)/depth.duckdb
	$(BIN)/abm run configs/variants/neigh_depth.yaml --workers $(WORKERS) --db $(V)/neigh_depth.duckdb
	$(BIN)/abm run configs/variants/segregation.yaml --workers $(WORKERS) --db $(V)/segregation.duckdb
	$(BIN)/abm run configs/variants/category_overlap.yaml --workers $(WORKERS) --db $(V)/category_overlap.duckdb
	$(BIN)/abm query $(V)/depth.duckdb nss_calibration.sql -p "times=[2000, 6000, 12000]"
	$(BIN)/abm query $(V)/depth.duckdb cv.sql
	$(BIN)/abm summary $(V)/neigh_depth.duckdb --neighbourhood
	$(BIN)/python -m analysis.trajectories $(V)/segregation.duckdb
	$(BIN)/abm query $(V)/category_overlap.duckdb category_summary.sql
	$(BIN)/abm figures $(V)/depth.duckdb --only nss_end,cv,cvSpread,disco --out $(V)/figures/depth
	$(BIN)/abm figures $(V)/neigh_depth.duckdb --only neigh --out $(V)/figures/neigh_depth
	$(BIN)/abm figures $(V)/category_overlap.duckdb --only catEvo,catBox --out $(V)/figures/category_overlap

beyond-language: $(STAMP)  ## beyond the paper: frequency-biased speaking, quorum sensing vs the plain game (1000 runs, about 5 CPU-minutes), docs/results_beyond.md
	$(BIN)/abm run configs/beyond/*.yaml --workers $(WORKERS) --db results/beyond/language.duckdb --replace
	$(BIN)/python -m analysis.beyond results/beyond/language.duckdb --figures docs/figures/beyond --page docs/results_beyond.md

# The same database as beyond-language: its experiments are named beyond_*_n1000, so the
# --replace of either target deletes only stale runs of its own experiments.
beyond-language-scaled: $(STAMP)  ## the same at N = 1000 on the scaled arena (240 runs, about 15 CPU-minutes), docs/results_beyond.md
	$(BIN)/abm run configs/beyond/scaled/*.yaml --workers $(WORKERS) --db results/beyond/language.duckdb --replace
	$(BIN)/python -m analysis.beyond results/beyond/language.duckdb --figures docs/figures/beyond --page docs/results_beyond.md

clean:  ## remove results/ (databases and figures); keeps .venv
	rm -rf results
