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

STUDY_SCENE ?= scenes/tiny.toml
STUDY_OUT   ?= out/study
STUDY_CELLS ?= 10
STUDY_SET   ?= particles.conductivity=10.0
# reference periods per pairing period: 3 rotations of full DEM for each
STUDY_REFS  ?= 0.25:12 0.5:6 1.0:3
STUDY_WORKERS ?= 1
STUDY_NAME  ?= study

VALIDATE_SCENE   ?= scenes/tiny.toml
VALIDATE_OUT     ?= out/validate
VALIDATE_SET     ?= particles.conductivity=10.0 time.tau=0.5 time.recorded_periods=4
VALIDATE_CHAINS  ?= random cycle none
VALIDATE_PERIODS ?= 60
VALIDATE_TWINS   ?= 1 2 3 4
VALIDATE_CELLS   ?= 10

.PHONY: deps install test demo report study validate bench-record bench-extrapolate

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

# What accuracy costs: one recording per pairing period (a quarter, half and
# full rotation), every DEM step sampled, then the sweep and its figures.
study: install
	mkdir -p $(STUDY_OUT)
	pids=""; for tr in $(STUDY_REFS); do tau=$${tr%:*}; \
	  $(YADE) yade_scripts/drum.py $(STUDY_SCENE) $(STUDY_OUT)/tau$$tau.h5 time.tau=$$tau \
	    time.reference_periods=$${tr#*:} time.sample_every=1 time.position_every=100000 $(STUDY_SET) \
	    > $(STUDY_OUT)/tau$$tau.log 2>&1 & pids="$$pids $$!"; \
	done; for p in $$pids; do wait $$p || { echo "a DEM run failed: see $(STUDY_OUT)/*.log"; exit 1; }; done
	$(PY) -m extrapolate study $(foreach tr,$(STUDY_REFS),$(STUDY_OUT)/tau$(firstword $(subst :, ,$(tr))).h5) \
	  --csv $(STUDY_OUT)/study.csv --cells $(STUDY_CELLS) --workers $(STUDY_WORKERS)
	cp $(STUDY_OUT)/study.csv figures/$(STUDY_NAME).csv
	$(PY) figures/study.py figures/$(STUDY_NAME).csv --name $(STUDY_NAME)

bench-record: install
	$(PY) benchmarks/bench_recording.py $(SCENE)

bench-extrapolate: install
	$(PY) benchmarks/bench_extrapolate.py

# How far to trust long extrapolations: the full DEM (recording 4 periods) over
# $(VALIDATE_PERIODS) periods and its twins perturbed at t1 by 1e-7 m
# (independent vectors), two runs at a time; then one extrapolation per chain
# mode over as many periods, each compared with the DEM and the twins'
# envelope; the figure.
validate: install
	mkdir -p $(VALIDATE_OUT)
	printf '%s\n' 0 $(VALIDATE_TWINS) | xargs -P 2 -I{} sh -c '\
	  if [ {} = 0 ]; then f=recording; extra=""; \
	  else f=twin{}; extra="time.perturbation=1e-7 time.perturb_at=\"t1\" time.twin={}"; fi; \
	  $(YADE) yade_scripts/drum.py $(VALIDATE_SCENE) $(VALIDATE_OUT)/$$f.h5 $(VALIDATE_SET) \
	    time.reference_periods=$(VALIDATE_PERIODS) $$extra > $(VALIDATE_OUT)/$$f.log 2>&1 \
	  || { echo "DEM run $$f failed: see $(VALIDATE_OUT)/$$f.log"; exit 255; }'
	for c in $(VALIDATE_CHAINS); do \
	  $(PY) -m extrapolate run $(VALIDATE_OUT)/recording.h5 --periods $(VALIDATE_PERIODS) \
	    --chain $$c -o $(VALIDATE_OUT)/extrapolation-$$c.h5 --quiet > $(VALIDATE_OUT)/run-$$c.json && \
	  $(PY) -m extrapolate compare $(VALIDATE_OUT)/recording.h5 $(VALIDATE_OUT)/extrapolation-$$c.h5 \
	    $(foreach k,$(VALIDATE_TWINS),--twin $(VALIDATE_OUT)/twin$(k).h5) --cells $(VALIDATE_CELLS) \
	    --cell-counts 5 10 20 40 --report $(VALIDATE_OUT)/report-$$c.json > /dev/null || exit 1; \
	done
	$(PY) figures/validate.py $(VALIDATE_OUT) $(VALIDATE_CHAINS)

