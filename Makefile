# Fast Lerp: one-command set-up on a fresh Debian 12 machine (as root).
#   make test   installs what is missing, builds the kernel, runs the tests
#   make bench  prints the benchmarks' figures
#   make extension  builds the Blender extension zip into build/extension/
#   make demo   renders the demo scene to out/demo.png and out/demo.exr
#   make calibrate       refits the node's Cycles proxy in lobe space (python -m bench.calibrate --lobe-space --write, ~30 min on the 2-vCPU VM, loaded)
#   make bench-standard  the nine-material benchmark against Cycles (python -m bench.standard, ~30 min)
#   make bench-many-lights  light tree, power CDF and Cycles on 120 lights (python -m bench.many_lights, ~3 min)
#   make bench-clean     adaptive sampling and the Quality presets (python -m bench.clean_image, ~5 min)
#   make paper-table     the paper's experiment: nine measured BRDFs against their Fast Lerp fits (python -m bench.paper_table, ~30 min)
#   make fuzz   10^5 mutated scene files loaded and rendered; counts by outcome (~10 min)
# A second run with nothing changed rebuilds nothing. Bench scripts run as modules of the
# repository root (python -m bench.NAME), so they import addon/ and bench/ without path edits.
SHELL := /bin/bash
.DEFAULT_GOAL := test

SYSTEM_PYTHON ?= /usr/bin/python3
VENV := .venv
PY := $(VENV)/bin/python
STAMPS := build/stamps
WHEELS := build/wheels

# What the kernel needs now and with the Vulkan backend; Chromium for the report's browser test;
# the OpenGL that bpy links and EEVEE draws with headless (glvnd's EGL, Mesa's EGL and llvmpipe).
APT_PACKAGES := build-essential cmake ninja-build python3-venv python3-dev \
	libvulkan-dev mesa-vulkan-drivers glslc chromium \
	libgl1 libegl1 libegl-mesa0 libgl1-mesa-dri

KERNEL_SOURCES := $(shell find cpp_kernel -type f -not -path '*/__pycache__/*' 2>/dev/null)
CPP_FILES := $(shell find cpp_kernel -type f \( -name '*.h' -o -name '*.cpp' -o -name '*.comp' -o -name '*.glsl' \) 2>/dev/null)

BLENDER_EXT := $(VENV)/lib/python3.11/site-packages/bpy/5.0/scripts/addons_core/bl_pkg/cli/blender_ext.py
EXTENSION_DIR := build/extension
EXTENSION_SOURCES := blender_manifest.toml __init__.py README.md $(shell find addon osl -type f -not -path '*/__pycache__/*' 2>/dev/null)

.PHONY: test setup system-packages kernel format format-check bench clean extension demo \
	calibrate bench-standard bench-many-lights bench-clean fuzz paper-table

system-packages:
	@missing=$$(dpkg-query -W -f='$${db:Status-Abbrev} $${Package}\n' $(APT_PACKAGES) 2>/dev/null \
		| awk '$$1 == "ii" {print $$2}' | sort > /tmp/fastlerp-apt-have; \
		for p in $(APT_PACKAGES); do grep -qx "$$p" /tmp/fastlerp-apt-have || echo "$$p"; done); \
	if [ -n "$$missing" ]; then \
		echo "installing system packages: $$missing"; \
		if [ "$$(id -u)" != 0 ]; then echo "error: root is needed to apt-get install: $$missing" >&2; exit 1; fi; \
		apt-get update -q && DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends $$missing; \
	fi

$(VENV)/.requirements: tests/requirements.txt | system-packages
	test -x $(PY) || $(SYSTEM_PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip==24.3.1
	$(PY) -m pip install -q -r tests/requirements.txt
	touch $@

$(STAMPS)/kernel: $(KERNEL_SOURCES) $(VENV)/.requirements
	@mkdir -p $(STAMPS) $(WHEELS)
	rm -f $(WHEELS)/fastlerp_kernel-*.whl
	$(PY) -m pip wheel -q --no-build-isolation --no-deps ./cpp_kernel -w $(WHEELS)
	$(PY) -m pip install -q --no-deps --force-reinstall $(WHEELS)/fastlerp_kernel-*.whl
	touch $@

setup: system-packages $(VENV)/.requirements $(STAMPS)/kernel
kernel: $(STAMPS)/kernel

format:
	$(VENV)/bin/clang-format -i $(CPP_FILES)
	$(VENV)/bin/ruff format .
	$(VENV)/bin/ruff check --fix .

format-check: $(VENV)/.requirements
	$(VENV)/bin/clang-format --dry-run --Werror $(CPP_FILES)
	$(VENV)/bin/ruff format --check .
	$(VENV)/bin/ruff check .

# The wheel goes where blender_manifest.toml names it; Blender's own builder makes the zip.
$(STAMPS)/extension: $(STAMPS)/kernel $(EXTENSION_SOURCES)
	rm -rf wheels $(EXTENSION_DIR) && mkdir -p wheels $(EXTENSION_DIR)
	cp $(WHEELS)/fastlerp_kernel-*.whl wheels/
	$(PY) $(BLENDER_EXT) validate .
	$(PY) $(BLENDER_EXT) build --source-dir . --output-dir $(EXTENSION_DIR)
	$(PY) $(BLENDER_EXT) validate $(EXTENSION_DIR)/fast_lerp-*.zip
	touch $@

extension: $(STAMPS)/extension

demo: setup extension
	mkdir -p out
	HOME=$$(mktemp -d) $(PY) -m bench.scenes.demo_scene out/demo.blend
	HOME=$$(mktemp -d) ./fast-lerp render out/demo.blend -o out/demo.png -o out/demo.exr

test: setup extension format-check
	HOME=$$(mktemp -d) $(PY) -m pytest -c tests/pytest.ini tests

bench: setup
	$(PY) -m bench.sampler
	$(PY) -m bench.kernel
	HOME=$$(mktemp -d) $(PY) -m bench.export

calibrate: setup
	HOME=$$(mktemp -d) $(PY) -m bench.calibrate --caps --write
	HOME=$$(mktemp -d) $(PY) -m bench.calibrate --lobe-space --write

bench-standard: setup
	HOME=$$(mktemp -d) $(PY) -m bench.standard

bench-many-lights: setup
	HOME=$$(mktemp -d) $(PY) -m bench.many_lights

bench-clean: setup
	HOME=$$(mktemp -d) $(PY) -m bench.clean_image

paper-table: setup
	HOME=$$(mktemp -d) $(PY) -m bench.paper_table

fuzz: setup
	HOME=$$(mktemp -d) $(PY) tests/fuzz/scene_fuzz.py --inputs 100000 --workers 2 --seed 1

clean:
	rm -rf build
