# One interpreter for everything: Debian's, which YADE runs on.
PY      := /usr/bin/python3
YADE    := yade -n -x
SUDO    := $(shell [ "$$(id -u)" -eq 0 ] || echo sudo)
APT     := yade python3-h5py python3-numpy python3-scipy python3-matplotlib \
           python3-numba python3-pytest python3-pip python3-setuptools python3-distributed
SCENE   ?= scenes/drum.toml
OUT     ?= out/demo
PERIODS ?= 100
CELLS   ?= 40
TWIN    ?= 1e-7
# the demo's figures: the committed ones (figures/) for the default scene and
# folder; beside the outputs for any other, so that they are not replaced
FIGURES ?= $(if $(and $(filter out/demo,$(OUT)),$(filter scenes/drum.toml,$(SCENE))),figures,$(OUT)/figures)

STUDY_OUT     ?= out/study
STUDY_CELLS   ?= 10
STUDY_GROUPS  ?= 1 2 4
STUDY_CHAINS  ?= none cycle random
STUDY_GRID    ?= full
STUDY_WORKERS ?= 1
STUDY_NAME  ?= study

VALIDATE_SCENE   ?= scenes/tiny.toml
VALIDATE_OUT     ?= out/validate
# a quarter rotation recorded 8 times (two rotations): pairing periods of a
# quarter, half and whole rotation (groups 1, 2, 4) and chains of their tables
VALIDATE_SET     ?= particles.conductivity=10.0 time.tau=0.25 time.recorded_periods=8
VALIDATE_REFS    ?= 120
VALIDATE_GROUP   ?= 2
VALIDATE_CHAINS  ?= random cycle none
VALIDATE_TWINS   ?= 1 2 3 4
VALIDATE_CELLS   ?= 10
VALIDATE_NAME    ?= validate

KILN_OUT    ?= out/kiln
KILN_TWINS  ?= 1 2
KILN_REFS   ?= 140
KILN_CHAINS ?= cycle none

.PHONY: deps install test demo report paper-law study validate validate-dem kiln bench-record bench-extrapolate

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

# The whole pipeline: the filled, settled and spun-up bed made once (kept in
# $(OUT)/bed.xml.bz2, loaded if already there); from it the DEM, recording
# $(DEMO_RECORDED) periods and saving its state at t1; from that state, as soon
# as it is there, $(DEMO_TWINS) twins moved by $(TWIN) m at t1, each running
# only its reference periods, beside the DEM's own; then extrapolation (the
# default chain of the recorded periods), comparison against the DEM and its
# twins, ParaView files, figures.  The DEMs are skipped when $(OUT)/dem.key
# shows they were made, complete, from the same scene file and settings
# (running `make demo` again redoes only what follows them).
DEMO_RECORDED ?= 4
DEMO_TWINS    ?= 1 2
DEMO_KEY = twin=$(TWIN) recorded=$(DEMO_RECORDED) twins=$(DEMO_TWINS) $$(md5sum < $(SCENE))
DEMO_SET = time.recorded_periods=$(DEMO_RECORDED)
demo: install
	mkdir -p $(OUT)
	@if [ "$$(cat $(OUT)/dem.key 2>/dev/null)" = "$(DEMO_KEY)" ]; then \
	  echo "the DEM runs in $(OUT) are those of this scene (dem.key): not run again"; \
	else \
	  rm -f $(OUT)/dem.key $(OUT)/t1.xml.bz2 $(OUT)/twin*.h5; \
	  $(YADE) yade_scripts/drum.py $(SCENE) bed=$(OUT)/bed.xml.bz2 || exit 1; \
	  $(YADE) yade_scripts/drum.py $(SCENE) $(OUT)/recording.h5 bed=$(OUT)/bed.xml.bz2 \
	    $(DEMO_SET) save_t1=$(OUT)/t1.xml.bz2 & dem=$$!; \
	  while [ ! -e $(OUT)/t1.xml.bz2 ]; do \
	    kill -0 $$dem 2>/dev/null || { wait $$dem; echo "the DEM failed before t1"; exit 1; }; \
	    sleep 5; \
	  done; \
	  twins=""; for k in $(DEMO_TWINS); do \
	    echo "twin $$k running from the state at t1 beside the DEM, log in $(OUT)/twin$$k.log"; \
	    $(YADE) yade_scripts/drum.py $(SCENE) $(OUT)/twin$$k.h5 from_t1=$(OUT)/t1.xml.bz2 \
	      $(DEMO_SET) time.perturbation=$(TWIN) time.perturb_at='"t1"' time.twin=$$k \
	      > $(OUT)/twin$$k.log 2>&1 & twins="$$twins $$!"; \
	  done; \
	  wait $$dem || { kill $$twins; exit 1; }; \
	  for t in $$twins; do wait $$t || { echo "a twin DEM failed: see $(OUT)/twin*.log"; exit 1; }; done; \
	  echo "$(DEMO_KEY)" > $(OUT)/dem.key; \
	fi
	$(MAKE) --no-print-directory report

# Everything after the DEM, from the files in $(OUT).
report: install
	$(PY) -m extrapolate run $(OUT)/recording.h5 --periods $(PERIODS) -o $(OUT)/extrapolation.h5 --quiet
	for f in recording $(DEMO_TWINS:%=twin%) extrapolation; do $(PY) -m extrapolate vtk $(OUT)/$$f.h5 $(OUT)/vtk; done
	$(PY) -m extrapolate compare $(OUT)/recording.h5 $(OUT)/extrapolation.h5 \
	  $(DEMO_TWINS:%=--twin $(OUT)/twin%.h5) --cells $(CELLS) --report $(OUT)/report.json
	mkdir -p $(FIGURES)
	$(PY) figures/demo.py $(OUT) --to $(FIGURES)

# The paper's conduction law (LIGGGHTS', its Eq. 2) on the demo's recording
# (`make demo` first): as the soft DEM's contacts conduct by it, and as those
# of a material of Young's modulus PAPER_YOUNG Pa would (the stiffness
# correction, docs/scenes.md); each run prints its heating times after t1.
PAPER_YOUNG ?= 7e10
paper-law: install
	@test -e $(OUT)/recording.h5 || { echo "no $(OUT)/recording.h5: run make demo first"; exit 2; }
	$(PY) -m extrapolate run $(OUT)/recording.h5 --periods $(PERIODS) --law paper \
	  -o $(OUT)/paper.h5 --quiet
	$(PY) -m extrapolate run $(OUT)/recording.h5 --periods $(PERIODS) --law paper \
	  --young $(PAPER_YOUNG) -o $(OUT)/paper-stiff.h5 --quiet

# What accuracy costs: every setting (pairing period of 1, 2 or 4 recorded
# quarter rotations, chain or not, n, maximum duration, scheme) on the DEM of
# `make validate` (run first if missing), against it and its twins; the
# figures and the summary.
study: install validate-dem
	mkdir -p $(STUDY_OUT)
	$(PY) -m extrapolate study $(VALIDATE_OUT)/recording.h5 \
	  $(foreach k,$(VALIDATE_TWINS),--twin $(VALIDATE_OUT)/twin$(k).h5) \
	  --groups $(STUDY_GROUPS) --chains $(STUDY_CHAINS) --grid $(STUDY_GRID) \
	  --csv $(STUDY_OUT)/study.csv --cells $(STUDY_CELLS) --workers $(STUDY_WORKERS)
	cp $(STUDY_OUT)/study.csv figures/$(STUDY_NAME).csv
	$(PY) figures/study.py figures/$(STUDY_NAME).csv --name $(STUDY_NAME)

bench-record: install
	$(PY) benchmarks/bench_recording.py $(SCENE)

bench-extrapolate: install
	$(PY) benchmarks/bench_extrapolate.py

# How far to trust long extrapolations: the full DEM (recording 8 quarter
# rotations) over $(VALIDATE_REFS) quarter rotations and its twins perturbed at
# t1 by 1e-7 m (independent vectors), two runs at a time; then one
# extrapolation per chain mode with a half-rotation pairing period over as
# long, each compared with the DEM and the twins' envelope; the figure.
validate: install validate-dem
	for c in $(VALIDATE_CHAINS); do \
	  $(PY) -m extrapolate run $(VALIDATE_OUT)/recording.h5 --group $(VALIDATE_GROUP) \
	    --periods $$(( $(VALIDATE_REFS) / $(VALIDATE_GROUP) )) --chain $$c \
	    -o $(VALIDATE_OUT)/extrapolation-$$c.h5 --quiet > $(VALIDATE_OUT)/run-$$c.json && \
	  $(PY) -m extrapolate compare $(VALIDATE_OUT)/recording.h5 $(VALIDATE_OUT)/extrapolation-$$c.h5 \
	    $(foreach k,$(VALIDATE_TWINS),--twin $(VALIDATE_OUT)/twin$(k).h5) --cells $(VALIDATE_CELLS) \
	    --cell-counts 5 10 20 40 --report $(VALIDATE_OUT)/report-$$c.json > /dev/null || exit 1; \
	done
	$(PY) figures/validate.py $(VALIDATE_OUT) $(VALIDATE_CHAINS) --name $(VALIDATE_NAME)

# The DEM and its twins of `make validate` (and `make study`), two runs at a
# time; skipped when $(VALIDATE_OUT)/dem.key shows they were made, complete,
# from the same scene file and settings.  (Each fills and spins up its own
# bed, as the documented results were made; drum.py's bed=FILE would share
# one, and give another realisation of the same flow.)
VALIDATE_KEY = $(VALIDATE_SET) refs=$(VALIDATE_REFS) twins=$(VALIDATE_TWINS) $$(md5sum < $(VALIDATE_SCENE))
validate-dem: install
	@mkdir -p $(VALIDATE_OUT)
	@if [ "$$(cat $(VALIDATE_OUT)/dem.key 2>/dev/null)" = "$(VALIDATE_KEY)" ]; then \
	  echo "the DEM runs in $(VALIDATE_OUT) are those of these settings (dem.key): not run again"; \
	else \
	  rm -f $(VALIDATE_OUT)/dem.key; \
	  printf '%s\n' 0 $(VALIDATE_TWINS) | xargs -P 2 -I{} sh -c '\
	    if [ {} = 0 ]; then f=recording; extra=""; \
	    else f=twin{}; extra="time.perturbation=1e-7 time.perturb_at=\"t1\" time.twin={}"; fi; \
	    echo "DEM run $$f, log in $(VALIDATE_OUT)/$$f.log"; \
	    $(YADE) yade_scripts/drum.py $(VALIDATE_SCENE) $(VALIDATE_OUT)/$$f.h5 $(VALIDATE_SET) \
	      time.reference_periods=$(VALIDATE_REFS) $$extra > $(VALIDATE_OUT)/$$f.log 2>&1 \
	    || { echo "DEM run $$f failed: see $(VALIDATE_OUT)/$$f.log"; exit 255; }' && \
	  echo "$(VALIDATE_KEY)" > $(VALIDATE_OUT)/dem.key; \
	fi


# The heated shell (scenes/kiln.toml): the DEM of a bed heated through its
# shell, recording one rotation, over $(KILN_REFS) quarter rotations, and its
# twins perturbed at t1 (the DEM part of `make validate`, run again only when
# its settings change); then the extrapolation over as long per chain mode,
# the bed's mean temperature and spread against the DEM's, the times to 50
# and 90 % of the wall temperature, the cost; the figure.
kiln: install
	$(MAKE) --no-print-directory validate-dem VALIDATE_SCENE=scenes/kiln.toml \
	  VALIDATE_OUT=$(KILN_OUT) VALIDATE_SET= VALIDATE_REFS=$(KILN_REFS) VALIDATE_TWINS="$(KILN_TWINS)"
	for c in $(KILN_CHAINS); do \
	  $(PY) -m extrapolate run $(KILN_OUT)/recording.h5 --periods $(KILN_REFS) --chain $$c \
	    -o $(KILN_OUT)/extrapolation-$$c.h5 --quiet > $(KILN_OUT)/run-$$c.json || exit 1; \
	done
	$(PY) -m extrapolate heating $(KILN_OUT)/recording.h5 \
	  $(foreach c,$(KILN_CHAINS),$(KILN_OUT)/extrapolation-$(c).h5) \
	  $(foreach k,$(KILN_TWINS),--twin $(KILN_OUT)/twin$(k).h5) --report $(KILN_OUT)/heating.json
	$(PY) figures/kiln.py $(KILN_OUT)/heating.json
