# Armature RL: the two commands a newcomer runs are `make demo` and `make test`.
# Each creates the virtual environments it needs on first use (Python 3.11,
# pinned bpy from PyPI, which brings numpy 1.26.4 as Blender ships it).

PYTHON     ?= python3.11
VENV       := .venv
VENV_50    := .venv-bpy50
VENV_42    := .venv-bpy42
BPY        := bpy==4.5.17
BPY_50     := bpy==5.0.1
BPY_42     := bpy==4.2.23 numpy==1.26.4
PYTEST     := pytest==9.2.0
# For research only (armature_rl/gym.py, the sweep's --ray), never in Blender: the engine tests use them.
RESEARCH   := gymnasium==1.4.0 ray==2.61.0
PY         := $(VENV)/bin/python
PY_50      := $(VENV_50)/bin/python
PY_42      := $(VENV_42)/bin/python
OUT        := out
BUILD      := build
BLENDER_EXT = $(shell $(1) -c "import pathlib, bpy; print(pathlib.Path(bpy.__file__).parents[2] / 'addons_core/bl_pkg/cli/blender_ext.py')")

.PHONY: demo demo-alphabet demo-word demo-sketch character test test-serial test-engine test-engine-1 test-engine-2 test-engine-3 test-blender test-blender-42 test-blender-50 validate build bench clean fuzz mutants

$(VENV)/.installed:
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --disable-pip-version-check $(BPY) $(PYTEST)
	touch $@

# A stamp of its own, so a .venv made before these pins gets them too (the ray wheel is 81 MB, 246 MB
# installed; with bpy, pytest and gymnasium a fresh .venv took 33 s here).
$(VENV)/.research: $(VENV)/.installed
	$(VENV)/bin/pip install --quiet --disable-pip-version-check $(RESEARCH)
	touch $@

$(VENV_50)/.installed:
	$(PYTHON) -m venv $(VENV_50)
	$(VENV_50)/bin/pip install --quiet --disable-pip-version-check $(BPY_50) $(PYTEST)
	touch $@

$(VENV_42)/.installed:
	$(PYTHON) -m venv $(VENV_42)
	$(VENV_42)/bin/pip install --quiet --disable-pip-version-check $(BPY_42) $(PYTEST)
	touch $@

# The main job: learn the seven-figure alphabet finely and draw it in Blender; then write a word.
# The two commands run at once (each learns on one core; their renders share both), each line
# of their log headed by its command and the seconds since it began (tools/launcher.py).
# The stills: Cycles at 4 samples, denoised (OpenImageDenoise ships in the bpy wheel), the contact
# sheet's tiles at a third of the size; the videos: Workbench with FXAA (scene/sheet.py). No --width or
# --height: they would size the videos too (960 x 720 costs 6.4 times 360 x 270), and the stills'
# default is 960 x 720, the videos' 360 x 270.
DEMO_RENDER := --samples 4 --denoise --force

demo: $(VENV)/.installed
	@mkdir -p $(OUT)
	@began=$$(date +%s); $(MAKE) --no-print-directory -j3 demo-alphabet demo-word character demo-sketch && \
	  echo "make demo: wrote $(OUT)/ in $$(( $$(date +%s) - began )) s"

demo-alphabet: $(VENV)/.installed
	@mkdir -p $(OUT)
	@ARMRL_LOG_PREFIX=alphabet $(PY) tools/launcher.py draw --rig arm4 --alphabet --preset fine --seed 0 \
	  --blend $(OUT)/alphabet.blend --fbx $(OUT)/alphabet.fbx --glb $(OUT)/alphabet.glb --svg $(OUT)/alphabet.svg \
	  --save-alphabet $(OUT)/alphabet.json --report $(OUT)/report.json --report-md $(OUT)/report.md \
	  --curves $(OUT)/learning_curves.svg --render $(OUT)/still.png --sheet $(OUT)/preview.png \
	  --video $(OUT)/drawing.mp4 --video-figure circle $(DEMO_RENDER)

demo-word: $(VENV)/.installed
	@mkdir -p $(OUT)
	@ARMRL_LOG_PREFIX=word $(PY) tools/launcher.py write "HELLO WORLD" --preset fine --seed 0 \
	  --blend $(OUT)/word.blend --json $(OUT)/word.json --svg $(OUT)/word.svg --glb $(OUT)/word.glb \
	  --render $(OUT)/word.png --video $(OUT)/word.mp4 $(DEMO_RENDER)

# A sketch of our own (tools/sketch_logo.py writes the SVG: a house and a heart), read by Blender's SVG
# importer and drawn as a text is written (draw --svg-in: fitted to the reach).
demo-sketch: $(VENV)/.installed
	@mkdir -p $(OUT)
	@$(PY) tools/sketch_logo.py $(OUT)/logo.svg
	@ARMRL_LOG_PREFIX=sketch $(PY) tools/launcher.py draw --svg-in $(OUT)/logo.svg --seed 0 \
	  --blend $(OUT)/sketch.blend --json $(OUT)/sketch.json --svg $(OUT)/sketch.svg \
	  --render $(OUT)/sketch.png --video $(OUT)/sketch.mp4 $(DEMO_RENDER)

# A user's character (Rigify's metarig with a mannequin, tools/character.py) writes HI with its right arm,
# through the path a user takes (write --open ... --chain); part of `make demo`, beside the other two.
character: $(VENV)/.installed
	@mkdir -p $(OUT)
	@$(PY) tools/character.py $(OUT)/character_scene.blend
	@ARMRL_LOG_PREFIX=character $(PY) tools/launcher.py write "HI" --open $(OUT)/character_scene.blend --armature metarig \
	  --chain upper_arm.R:hand.R --board Board --seed 0 --blend $(OUT)/character.blend \
	  --render $(OUT)/character.png --video $(OUT)/character.mp4 --engine WORKBENCH --force

# The five tiers two at a time (the machines have 2 cores; each tier runs in one process); each
# tier's output is shown whole when it ends (--output-sync), so the logs do not mix. The engine tier
# holds about as much work as two bpy tiers (about 155 s alone, the bpy tiers about 57 s each), so it
# runs as three targets of about 50 s: test-engine-2 (the files of ENGINE_2), test-engine-3 (those of
# ENGINE_3) and test-engine-1 (every other file of tests/engine: a new file lands there), so each
# engine test runs once (test_writing and test_text_record share a learned text: both in ENGINE_3).
# make starts the targets in the order of TIERS as slots free up, and seven
# pieces of about 50 s fill both slots about equally (bpy 4.2, the engine's first third, bpy 4.5,
# its second, bpy 5.0 beside its last, then the validator). `make test-engine` still runs the whole
# engine tier in one process, and `make test-serial` the targets one after another.
ENGINE_2 := tests/engine/test_bench.py tests/engine/test_kinematics.py tests/engine/test_fuzz.py tests/engine/test_world.py \
  tests/engine/test_fine.py
ENGINE_3 := tests/engine/test_writing.py tests/engine/test_text_record.py tests/engine/test_sweep.py tests/engine/test_processes.py \
  tests/engine/test_cli_write.py
TIERS := test-blender-42 test-engine-1 test-blender test-engine-3 test-blender-50 test-engine-2 validate

test:
	@echo "make test: $(words $(TIERS)) targets (the engine tier in three), two at a time; each one's log is shown when it ends"
	@$(MAKE) --no-print-directory -j2 --output-sync=target $(TIERS)

test-serial: $(TIERS)

test-engine: $(VENV)/.installed $(VENV)/.research
	$(PY) -m pytest tests/engine -q -p no:cacheprovider

test-engine-1: $(VENV)/.installed $(VENV)/.research
	$(PY) -m pytest tests/engine $(addprefix --ignore=,$(ENGINE_2) $(ENGINE_3)) -q -p no:cacheprovider

test-engine-2: $(VENV)/.installed $(VENV)/.research
	$(PY) -m pytest $(ENGINE_2) -q -p no:cacheprovider

test-engine-3: $(VENV)/.installed $(VENV)/.research
	$(PY) -m pytest $(ENGINE_3) -q -p no:cacheprovider

# The manifest through each Blender's validator, then the build; the engine must be in the zip (its
# listing read by Python: `zipfile -l | grep -q` closed the pipe early and printed a BrokenPipeError).
validate: $(VENV)/.installed $(VENV_50)/.installed $(VENV_42)/.installed
	$(PY_42) "$(call BLENDER_EXT,$(PY_42))" validate .
	$(PY) "$(call BLENDER_EXT,$(PY))" validate .
	$(PY_50) "$(call BLENDER_EXT,$(PY_50))" validate .
	rm -rf $(BUILD)/validate && mkdir -p $(BUILD)/validate
	$(PY) "$(call BLENDER_EXT,$(PY))" build --source-dir . --output-dir $(BUILD)/validate
	$(PY) -c "import sys, zipfile; names = zipfile.ZipFile(sys.argv[1]).namelist(); \
	  sys.exit(0 if any('armature_rl/core/rig.py' in n for n in names) else 'armature_rl/core/rig.py is not in ' + sys.argv[1])" \
	  $(BUILD)/validate/armature_rl-*.zip

test-blender: $(VENV)/.installed
	$(PY) -m pytest tests/blender -q -p no:cacheprovider

test-blender-42: $(VENV_42)/.installed
	$(PY_42) -m pytest tests/blender -q -p no:cacheprovider

test-blender-50: $(VENV_50)/.installed
	$(PY_50) -m pytest tests/blender -q -p no:cacheprovider

# The stateful test of the operators, much longer than in `make test` (20 seeds of 1,000 steps each).
FUZZ_STEPS ?= 1000
FUZZ_SEEDS ?= 1,2,3,4,5,6,7,8,9,10,11,12,13,14,15,16,17,18,19,20
fuzz: $(VENV)/.installed
	ARMRL_FUZZ_STEPS=$(FUZZ_STEPS) ARMRL_FUZZ_SEEDS=$(FUZZ_SEEDS) $(PY) -m pytest tests/blender/test_stateful.py -q -p no:cacheprovider

# One-line mutants (tools/mutant_list.py, each found by its text in the extension's sources), each
# against its own tests: killed and survived; exit 1 under 90 % killed, 2 when an entry's text is
# found nowhere or more than once (named, not counted). Not part of `make test` (a few minutes).
mutants: $(VENV)/.installed
	$(PY) tools/mutants.py

# The zip to install from disk in Blender (Edit > Preferences > Get Extensions > Install from Disk).
build: $(VENV)/.installed
	mkdir -p $(BUILD)
	$(PY) "$(call BLENDER_EXT,$(PY))" build --source-dir . --output-dir $(BUILD)

# The benchmark's results go to bench/_results/ (not tracked); docs/benchmark.md keeps the table.
bench: $(VENV)/.installed
	$(PY) bench/run.py

clean:
	rm -rf $(OUT) $(BUILD)
