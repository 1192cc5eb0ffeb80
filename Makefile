# Two commands on a fresh machine:  make demo   (set-up + the main job)   and   make test
VENV   ?= .venv
PY     := $(VENV)/bin/python
PIP    := $(VENV)/bin/pip
STAMP  := $(VENV)/.installed

.PHONY: setup test demo docs-screenshot bench-latency bench-synth clean

setup: $(STAMP)

# libLLVM 19 is what Mitsuba's llvm_ad_rgb variant loads (Debian's default LLVM crashes or is refused).
$(STAMP): pyproject.toml
	@command -v apt-get >/dev/null && ! ldconfig -p | grep -q libLLVM.so.19 && \
		(apt-get install -y -q libllvm19 >/dev/null || echo "warning: could not install libllvm19; rendering will not work") || true
	@# pyrealsense2 (the realsense extra) loads libusb-1.0 even to read a recording.
	@command -v apt-get >/dev/null && ! ldconfig -p | grep -q libusb-1.0.so.0 && \
		(apt-get install -y -q libusb-1.0-0 >/dev/null || echo "warning: could not install libusb-1.0-0; RealSense input will not work") || true
	@# the web page's test drives Debian's Chromium (playwright, no browser download)
	@command -v apt-get >/dev/null && ! command -v chromium >/dev/null && \
		(apt-get install -y -q chromium >/dev/null || echo "warning: could not install chromium; the web page test will be skipped") || true
	python3.11 -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	$(PIP) install -q torch==2.14.1 torchvision==0.29.1
	$(PIP) install -q -e ".[all]"
	@# SAM 2 (the sam2 extra) is a source package: built without CUDA, against the PyTorch installed above
	$(PIP) install -q "setuptools>=70"
	SAM2_BUILD_CUDA=0 $(PIP) install -q --no-build-isolation "sam2==1.1.0"
	touch $(STAMP)

test: setup
	$(PY) -m pytest -q

demo: setup
	$(VENV)/bin/aispo demo --out demo_out

# docs/img/web.png: the web page as its browser test sees it (a plain test run writes nothing in the tree)
docs-screenshot: setup
	AISPO_DOCS_SCREENSHOT=1 $(PY) -m pytest -q tests/test_web.py

bench-synth: setup
	$(PY) benchmarks/synth_throughput.py

bench-latency: setup
	$(PY) benchmarks/latency.py --preset tiny
	$(PY) benchmarks/latency.py --preset paper

clean:
	rm -rf $(VENV) demo_out .pytest_cache
