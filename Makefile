# shaker — the two commands that matter: `make demo` and `make test`.
SHELL := /bin/bash
CARGO ?= cargo
APT_PKGS := build-essential pkg-config libhdf5-dev hdf5-tools
TEST_PKGS := lammps lammps-examples liggghts openmpi-bin cmake dpkg-dev patch xz-utils
# a private single-node Slurm for tests/slurm_cluster.rs (the tests start and stop their own daemons)
TEST_PKGS += slurm-wlm munge
APT_PKGS += fonts-dejavu-core
PY_PKGS := numpy scipy h5py

.PHONY: all build deps deps-test demo test lint bench clean patched-lammps reproduce convergence modulus lammps-step validate-beds validate-blade-beds

all: build

# $(call install_missing,PACKAGES): apt-get install the Debian packages that are not installed
install_missing = @missing=""; for p in $(1); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then echo "installing:$$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; fi

# $(call atomically,COMMAND,FILE): COMMAND's output into FILE by way of FILE.tmp (an
# interrupted command leaves no FILE that looks finished)
atomically = $(1) > $(2).tmp && mv $(2).tmp $(2)

# Install what is missing, and only that (Debian packages via apt-get).
deps:
	$(call install_missing,$(APT_PKGS))

deps-test: deps
	$(call install_missing,$(TEST_PKGS))
	@python3 -c "import numpy, scipy, h5py" 2>/dev/null || python3 -m pip install -q $(PY_PKGS) || echo "warning: numpy/scipy/h5py unavailable: their comparison tests are skipped"

build: deps
	$(CARGO) build --release

# The main job on the native engine: a two-point Gamma sweep, deck -> run -> spectra -> fit ->
# report, in runs/demo (incremental: a second `make demo` has nothing to do).
demo: build
	./target/release/shaker config check workflows/demo.toml
	./target/release/shaker make workflows/demo.toml -j 2
	./target/release/shaker status workflows/demo.toml
	@echo "report: runs/demo/report/summary.md"

# The paper's study at the paper's scale on the native engine (results/plati2020/): first the
# convergence runs that chose its modulus and time step, then the eight points of
# workflows/plati2020.toml (workspace $(STUDY_WS)).
# Hours of CPU on a 2-core machine (see the README); resumable: an interrupted run continues
# from its last checkpoint when this is run again.
convergence: build
	./target/release/shaker make workflows/plati2020_convergence.toml -j 2 -k
	results/plati2020/convergence.sh

STUDY_WS = runs/plati2020-e2e10

reproduce: build convergence
	./target/release/shaker make workflows/plati2020.toml -j 2 -k
	./target/release/shaker status workflows/plati2020.toml
	$(call atomically,./target/release/shaker observables workflows/plati2020.toml,results/plati2020/observables_study.md)
	STUDY=$(STUDY_WS) sh results/plati2020/fit_tables.sh
	rm -rf results/plati2020/report && mkdir -p results/plati2020/report/figures
	cp $(STUDY_WS)/report/report.md $(STUDY_WS)/report/summary.md $(STUDY_WS)/report/summary.json results/plati2020/report/
	cp $(STUDY_WS)/report/figures/*.png results/plati2020/report/figures/

# The study at the earlier setting (workflows/plati2020_e2e9.toml: E = 2e9 Pa, dt = 2e-6 s)
# against the study (results/plati2020/modulus.md): another 1.6 core-hours for the first.
modulus: reproduce
	./target/release/shaker make workflows/plati2020_e2e9.toml -j 2 -k
	$(call atomically,./target/release/shaker observables workflows/plati2020_e2e9.toml --json,runs/plati2020/observables.json)
	$(call atomically,./target/release/shaker observables workflows/plati2020.toml --json,$(STUDY_WS)/observables.json)
	$(call atomically,python3 results/plati2020/modulus.py runs/plati2020 $(STUDY_WS),results/plati2020/modulus.md)

# Stock LAMMPS's own time-step dependence at the study's modulus, from the convergence beds
# (results/plati2020/lammps_step.md; ~45 min of LAMMPS at -j 2 here).
lammps-step: build
	./target/release/shaker make workflows/plati2020_lammps_step.toml -j 2 -k
	$(call atomically,./target/release/shaker observables workflows/plati2020_lammps_step.toml --json,runs/plati2020-lammps-step/observables.json)
	$(call atomically,python3 results/plati2020/lammps_step.py runs/plati2020-lammps-step/observables.json,results/plati2020/lammps_step.md)

# LAMMPS against the native engine from the three settled beds at the study's setting, native
# walls as stock LAMMPS's and as the defaults (results/plati2020/validate_e2e10_beds/; ~40 min).
validate-beds: build
	results/plati2020/validate_beds.sh e2e10 ./target/release/shaker
	python3 results/plati2020/validate_table.py $(addprefix results/plati2020/validate_e2e10_beds/,stock-a stock-b stock-c default-a default-b default-c)

validate-blade-beds: build
	results/plati2020/validate_beds.sh blade ./target/release/shaker
	python3 results/plati2020/validate_table.py $(addprefix results/plati2020/validate_blade_beds/,stock-a stock-b stock-c default-a default-b default-c)

lint: deps
	$(CARGO) fmt --check
	$(CARGO) clippy --all-targets -- -D warnings

# LAMMPS from Debian's source with patches/ applied (cached in ~/.cache/shaker; a rebuild is
# skipped while source and patches are unchanged). The test suite audits it.
patched-lammps: build deps-test
	./target/release/shaker engine build --patched

test: deps-test lint patched-lammps
	$(CARGO) test --release

bench: deps-test
	$(CARGO) bench

clean:
	$(CARGO) clean
