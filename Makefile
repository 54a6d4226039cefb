# Two commands do all the set-up on a fresh Debian machine:
#   make demo   venv + package + lavapipe (when missing), then the demo gallery into out/
#   make test   the same set-up, then the test suite
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: setup vulkan x11 browser demo test test-128 bench lint clean

setup: $(STAMP) vulkan

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

vulkan:
	@bash scripts/ensure_vulkan.sh

# tests/test_viewer.py opens a real window under Xvfb: X11 tools and the [viewer] extra
# (rendercanvas + glfw). Only `make test` needs them, `make demo` does not.
x11: $(STAMP)
	@bash scripts/ensure_x11.sh
	@$(PY) -c "import rendercanvas, glfw" 2>/dev/null || $(PY) -m pip install --quiet -e '.[viewer]'

demo: setup
	GPU_SHADING_ADAPTER=$${GPU_SHADING_ADAPTER:-auto} $(PY) -m demos.gallery --out out

# tests/integration/test_batch.py opens the batch gallery in headless Chromium.
browser:
	@bash scripts/ensure_browser.sh

test: setup x11 browser
	GPU_SHADING_ADAPTER=cpu $(PY) -m pytest
	GPU_SHADING_ADAPTER=cpu $(PY) scripts/render_manifest.py --check docs/manifest.json
	@$(MAKE) --no-print-directory test-128

# The GPU tests again with llvmpipe's 128-bit vectors (what it compiles for on CPUs
# without AVX2 and on ARM64), then the manifest at that width: every demo scene, backend,
# mode and interpolation must hash as recorded, as at the default width just above
# (docs/backends.md, "128-bit vectors"). test_vector_width's 256/128 pair ran above.
test-128: setup
	GPU_SHADING_ADAPTER=cpu LP_NATIVE_VECTOR_WIDTH=128 $(PY) -m pytest tests/gpu \
	  --deselect tests/gpu/test_vector_width.py::test_128_bit_vectors_do_not_crash_and_match_256
	GPU_SHADING_ADAPTER=cpu LP_NATIVE_VECTOR_WIDTH=128 $(PY) scripts/render_manifest.py --check docs/manifest.json

# The slow studies: thorough property tests, slow-marked tests, and the benchmarks
# (compute vs pipeline, specialised vs general, the speed targets, the accuracy-vs-time
# study with peers).
bench: setup
	$(PY) -m pip install --quiet -e '.[bench]'
	GPU_SHADING_ADAPTER=cpu HYPOTHESIS_PROFILE=thorough $(PY) -m pytest -m 'slow or not slow' tests/gpu/test_hard_cases.py
	GPU_SHADING_ADAPTER=cpu $(PY) -m pytest -m slow
	GPU_SHADING_ADAPTER=$${GPU_SHADING_ADAPTER:-auto} $(PY) -m benchmarks --backends
	GPU_SHADING_ADAPTER=$${GPU_SHADING_ADAPTER:-auto} $(PY) -m benchmarks --specialization
	GPU_SHADING_ADAPTER=$${GPU_SHADING_ADAPTER:-auto} $(PY) -m benchmarks --targets
	GPU_SHADING_ADAPTER=$${GPU_SHADING_ADAPTER:-auto} $(PY) -m benchmarks --study --out out/study

lint: setup
	$(PY) -m ruff check gpu_shading benchmarks tests demos
	$(PY) -m ruff format --check gpu_shading benchmarks tests demos

clean:
	rm -rf $(VENV) out build dist *.egg-info
