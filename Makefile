# ipmpi: set-up from nothing, demo and tests.  Every target installs what is missing first.
SHELL := /bin/bash
VENV  := .venv
PY    := $(VENV)/bin/python
STAMP := $(VENV)/.ipmpi-setup
# Debian packages: Open MPI and the MPI build of HDF5.
APT_PKGS := openmpi-bin libopenmpi-dev libhdf5-openmpi-dev pkg-config python3-venv
export OMPI_ALLOW_RUN_AS_ROOT := 1
export OMPI_ALLOW_RUN_AS_ROOT_CONFIRM := 1
export OMPI_MCA_btl_vader_single_copy_mechanism := none
export OMPI_MCA_rmaps_base_oversubscribe := 1
export PRTE_MCA_rmaps_default_mapping_policy := :oversubscribe
export NUMBA_NUM_THREADS := 1
export OMP_NUM_THREADS := 1
MPIRUN := mpirun --oversubscribe

.PHONY: setup system demo test bench verify scaling clean
setup: $(STAMP)

system:
	@if ! command -v mpicc >/dev/null || ! pkg-config --exists hdf5-openmpi 2>/dev/null; then \
	  echo "== installing Debian packages: $(APT_PKGS)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $(APT_PKGS) >/dev/null; \
	fi

$(STAMP): pyproject.toml
	@$(MAKE) --no-print-directory system
	@echo "== building $(VENV) (numpy, numba, mpi4py, h5py against parallel HDF5)"
	@test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install -q -U pip setuptools wheel Cython pkgconfig numpy mpi4py
	@if ! $(PY) -c "import h5py,sys; sys.exit(0 if h5py.get_config().mpi else 1)" 2>/dev/null; then \
	  echo "== building h5py against parallel HDF5 (takes a few minutes)"; \
	  CC=mpicc HDF5_MPI=ON HDF5_PKGCONFIG_NAME=hdf5-openmpi \
	    $(PY) -m pip install -q --no-binary=h5py --no-build-isolation --force-reinstall --no-deps h5py; \
	fi
	$(PY) -m pip install -q --no-build-isolation -e '.[test]'
	@$(PY) -c "import h5py; assert h5py.get_config().mpi, 'h5py is not built against parallel HDF5'"
	@touch $(STAMP)

demo: setup
	$(MPIRUN) -n 2 $(VENV)/bin/ipmpi sedov_cylindrical --out demo.h5
	$(VENV)/bin/ipmpi plot demo.h5 --field rho -o demo.png
	@echo "== wrote demo.h5, demo.xdmf and demo.png"

# two test files at a time (pytest-xdist; a file's tests stay together, so its module fixtures run once): much of
# the suite is Python's start-up and 1-rank runs, which leave the second core idle
TEST_JOBS ?= 2
test: setup
	$(PY) -m pytest -q -n $(TEST_JOBS) --dist loadfile tests

bench: setup
	$(PY) scaling/benchmark.py --json scaling/results/benchmark.json | tee scaling/results/benchmark.txt

# regenerate every verification table and picture (about 15 minutes on 2 cores)
verify: setup
	$(PY) scaling/verify.py
	$(PY) scaling/verify_scenes.py
	$(PY) scaling/sod_convergence.py
	$(PY) scaling/tuning.py

# strong and weak scaling series (3 and 4 ranks oversubscribed, marked) and the communication model
scaling: setup
	$(PY) scaling/strong.py --ranks 1 2 3 4 --repeat 3
	$(PY) scaling/weak.py --ranks 1 2 3 4 --repeat 3
	$(PY) scaling/comm_model.py

clean:
	rm -rf $(VENV) build *.egg-info
