# Partitioned FSI framework: every target pulls in `setup` (idempotent; a second run does nothing).
SHELL := /bin/bash
.DEFAULT_GOAL := help
ROOT := $(CURDIR)
B := $(ROOT)/build
VENV := $(ROOT)/.venv
PY := $(VENV)/bin/python
PYTHON312 ?= $(firstword $(wildcard $(HOME)/.pyenv/versions/3.12*/bin/python3.12) $(shell command -v python3.12))
FOAM_SRC := $(B)/OpenFOAM-v1912
ADAPTER_LIB := $(B)/lib/libfsiSocketCoupler.so
ADAPTER_SRC := $(wildcard fluid_openfoam/adapter/*.[CH] fluid_openfoam/adapter/Make/*)
MOTION_SRC := $(wildcard mesh_motion/openfoam/*.[CH] mesh_motion/openfoam/Make/*)
export PYTHONPATH := $(ROOT)
export WM_PROJECT_DIR := /usr/share/openfoam
export OPENBLAS_NUM_THREADS ?= 1
export OMPI_ALLOW_RUN_AS_ROOT := 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM := 1

.PHONY: help setup test test-fast run check-fluid check-coupler check-solid check-mesh-motion clean \
        bench-flap bench-fsi1 bench-fsi3 bench-cfd3 bench-tube bench-tube-dt stress-flap bench-valve2d bench-valve3d \
        bench-arch bench-arch-coarse bench-arch-pulsatile bench-time-order

help:
	@echo "make setup        install apt packages, OpenFOAM v1912 headers, the adapter, the venv"
	@echo "make run          the main job: default case end to end, with a plot"
	@echo "make test         the test suite (what CI runs)"
	@echo "make check-fluid | check-coupler | check-solid | check-mesh-motion"
	@echo "make bench-flap | bench-fsi1 | bench-fsi3 | bench-cfd3 | bench-tube | bench-tube-dt | stress-flap | bench-valve2d | bench-valve3d | bench-arch | bench-arch-coarse | bench-arch-pulsatile"

MOTION_LIB := $(if $(wildcard mesh_motion/openfoam/Make/files),$(B)/lib/libfsiMeshMotion.so)

setup: $(B)/.apt.stamp $(FOAM_SRC)/.headers.stamp $(ADAPTER_LIB) $(MOTION_LIB) $(VENV)/.stamp

$(B)/.apt.stamp: scripts/setup_apt.sh
	@mkdir -p $(B)
	bash scripts/setup_apt.sh
	@touch $@

$(FOAM_SRC)/.headers.stamp: $(B)/.apt.stamp fluid_openfoam/setup_headers.sh
	bash fluid_openfoam/setup_headers.sh $(B)
	@touch $@

$(ADAPTER_LIB): $(FOAM_SRC)/.headers.stamp fluid_openfoam/build_adapter.sh $(ADAPTER_SRC)
	bash fluid_openfoam/build_adapter.sh $(B) fluid_openfoam/adapter libfsiSocketCoupler

$(B)/lib/libfsiMeshMotion.so: $(FOAM_SRC)/.headers.stamp fluid_openfoam/build_adapter.sh $(MOTION_SRC)
	bash fluid_openfoam/build_adapter.sh $(B) mesh_motion/openfoam libfsiMeshMotion

$(VENV)/.stamp: requirements.txt
	@test -n "$(PYTHON312)" || { echo "setup: Python 3.12 not found (pyenv 3.12 expected)"; exit 1; }
	@test -x $(PY) || $(PYTHON312) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -r requirements.txt
	@touch $@

test: setup
	$(PY) -m pytest -q -ra tests

test-fast: setup
	$(PY) -m pytest -q -ra -m "not slow" tests

run: setup
	$(PY) -m cases.main_job

check-fluid: setup
	$(PY) -m cases.checks.fluid

check-coupler: setup
	$(PY) -m coupler.checks

# observed order in dt of the second-order coupled 1-D tube (build/bench/tube1d_order.json)
bench-time-order: setup
	$(PY) -m coupler.reference.tube1d_order

check-solid: setup
	$(PY) -m solid_fenicsx.checks

check-mesh-motion: setup
	$(PY) -m cases.checks.mesh_motion

bench-flap: setup
	$(PY) -m cases.perpendicular_flap.bench

bench-fsi1: setup
	$(PY) -m cases.turek_hron.bench_fsi1

# CFD3: FSI3's flow with the flag rigid, the fluid alone on bench-fsi3's level-2 mesh (no layers,
# the wake box) with GAMG on the pressure (docs/results/turek_hron.md, "CFD3"): 16 s from rest
bench-cfd3: setup
	$(PY) -m cases.turek_hron.bench_cfd3 --level 2 --wake 0.4 --p-solver GAMG --end 16 --name cfd3

# FSI3 at fluid levels 1, 1.5 and 2 on the meshes without layers with the wake box (0.4 m; gmsh
# makes them the same at every call): dt 2e-3, the flap's fluid settings with 2 PIMPLE outer
# correctors and GAMG on the pressure, serial-implicit IQN-ILS on the displacement at relative 1e-6
# (the measured choices: docs/results/turek_hron.md; level 2 with the fluid on 2 ranks, 27 min),
# then build/bench/fsi3.json
FSI3 := --dt 2e-3 --flap-solvers --p-solver GAMG --outer 2 --scheme serial-implicit --limits 1e-6 --wake 0.4
bench-fsi3: setup
	$(PY) -m cases.turek_hron.bench_fsi3 --level 1 $(FSI3) --out build/runs/fsi3_l1_wake0.4_gamg --name fsi3_l1_wake0.4_gamg
	$(PY) -m cases.turek_hron.bench_fsi3 --level 1.5 $(FSI3) --out build/runs/fsi3_l1.5_wake0.4_gamg --name fsi3_l1.5_wake0.4_gamg
	$(PY) -m cases.turek_hron.bench_fsi3 --level 2 $(FSI3) --fluid-ranks 2 --out build/runs/fsi3_l2_wake0.4_gamg_r2 --name fsi3_l2_wake0.4_gamg_r2
	$(PY) -m cases.turek_hron.bench_fsi3 --collect fsi3_l1_wake0.4_gamg fsi3_l1.5_wake0.4_gamg fsi3_l2_wake0.4_gamg_r2

bench-tube: setup
	$(PY) -m cases.elastic_tube_3d.bench

bench-tube-dt: setup
	$(PY) -m cases.elastic_tube_3d.bench_dt

stress-flap: setup
	$(PY) -m cases.perpendicular_flap.bench_stress

# coupled runs on several ranks (a few minutes): the flap's fluid on 2 ranks against serial, the cost
# of one interface exchange at 1e4 / 1e5 points, how the solid's ranks wait, the 3-D tube's strong
# scaling (build/bench/scaling.json)
.PHONY: bench-scaling
bench-scaling: setup
	$(PY) -m cases.perpendicular_flap.bench_ranks
	$(PY) -m cases.checks.exchange
	$(PY) -m cases.checks.rank_wait
	$(PY) -m cases.elastic_tube_3d.bench_scaling

bench-valve2d: setup
	$(PY) -m cases.valve_2d.bench

# the paper-size Taylor-Hood run (cost at the paper's unknowns), the Crouzeix-Raviart run with
# leaflet contact (the closing), and the held-closed leak study (measured: ~12 + 24 + 6 min, 50 min in all)
bench-valve3d: setup
	$(PY) -m cases.valve_3d.bench
	$(PY) -m cases.valve_3d.bench --pair crouzeix_raviart --contact 1e9 --tag cr
	$(PY) -m cases.valve_3d.bench_closed

# medium mesh, the whole plan: steady runs, the steady coupling comparison, the pulsatile three- and
# one-layer IQN-ILS runs (three cycles) and the pulsatile loose / Aitken comparison over one cycle (~3 h)
bench-arch: setup
	$(PY) -m cases.aortic_arch.bench --pulsatile --compare-cycles 1

bench-arch-coarse: setup
	$(PY) -m cases.aortic_arch.bench --coarse

# coarse pulsatile runs (35-60 min, depending on the load; the last is the time-step check), merged into build/bench/arch_coarse.json
ARCH_PULSATILE := pulsatile_Re4000_3layer pulsatile_Re4000_1layer pcompare_Re4000_3layer_explicit pcompare_Re4000_3layer_aitken \
	pulsatile_Re4000_3layer_dt0.005
bench-arch-pulsatile: setup
	$(PY) -m cases.aortic_arch.bench --coarse --merge --pulsatile --only $(ARCH_PULSATILE)

clean:
	rm -rf $(B)/checks $(B)/bench $(B)/runs
