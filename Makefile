# One interpreter for everything: Debian's, which YADE runs on.
PY      := /usr/bin/python3
YADE    := yade -n -x
SUDO    := $(shell [ "$$(id -u)" -eq 0 ] || echo sudo)
APT     := yade python3-h5py python3-numpy python3-scipy python3-matplotlib \
           python3-numba python3-pytest python3-pip python3-setuptools
SCENE   ?= scenes/drum.toml
OUT     ?= out/demo
PERIODS ?= 100
CELLS   ?= 40
TWIN    ?= 1e-7

.PHONY: deps install test demo report bench-record bench-extrapolate

# Installs only the Debian packages that are missing: safe to run twice.
deps:
	@missing=""; for p in $(APT); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  $(SUDO) apt-get update -q && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -q --no-install-recommends $$missing; \
	fi

# The project itself, editable, into Debian's interpreter (no build isolation:
# everything it needs comes from apt).
install: deps
	$(SUDO) $(PY) -m pip install -q --no-deps --no-build-isolation --break-system-packages -e .

test: install
	$(PY) -m pytest -q

# The whole pipeline: the DEM and its twin (moved by $(TWIN) m at t0) run side
# by side, one per core; then extrapolation, comparison, ParaView files, figures.
demo: install
	mkdir -p $(OUT)
	@echo "twin DEM running beside it, log in $(OUT)/twin.log"
	$(YADE) yade_scripts/drum.py $(SCENE) $(OUT)/twin.h5 time.perturbation=$(TWIN) \
	  > $(OUT)/twin.log 2>&1 & twin=$$!; \
	$(YADE) yade_scripts/drum.py $(SCENE) $(OUT)/recording.h5 || { kill $$twin; exit 1; }; \
	wait $$twin || { echo "the twin DEM failed: see $(OUT)/twin.log"; exit 1; }
	$(MAKE) --no-print-directory report

# Everything after the DEM, from the files in $(OUT).
report: install
	$(PY) -m extrapolate run $(OUT)/recording.h5 --periods $(PERIODS) -o $(OUT)/extrapolation.h5 --quiet
	for f in recording twin extrapolation; do $(PY) -m extrapolate vtk $(OUT)/$$f.h5 $(OUT)/vtk; done
	$(PY) -m extrapolate compare $(OUT)/recording.h5 $(OUT)/extrapolation.h5 --twin $(OUT)/twin.h5 \
	  --cells $(CELLS) --report $(OUT)/report.json
	$(PY) figures/demo.py $(OUT)

bench-record: install
	$(PY) benchmarks/bench_recording.py $(SCENE)

bench-extrapolate: install
	$(PY) benchmarks/bench_extrapolate.py
