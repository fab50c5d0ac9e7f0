# parke: the two commands are `make demo` and `make test`.  Everything else
# (configure, build, sanitizer build) happens on the way.
BUILD    ?= build
ASAN     ?= build/asan
JOBS     ?= $(shell nproc 2>/dev/null || echo 2)
CMAKE_FLAGS ?=

# Debian packages the build, the tests and the demo need.
PKGS = cmake make gcc clang pkg-config ffmpeg \
       libavcodec-dev libavformat-dev libswscale-dev libavutil-dev libdav1d-dev \
       libpng-dev libxml2-dev libcmocka-dev libv4l-dev libcairo2-dev \
       libdlib-data opencv-data libsdl2-dev

SUDO := $(shell [ "$$(id -u)" = 0 ] || echo sudo)

.PHONY: all deps bench-deps build asan test demo bench fuzz clean

all: build

# make bench's optical-flow oracle (tests/bench/oracle-flow.py) also needs these.
BENCH_PKGS = python3-numpy python3-opencv

deps:
	@$(call install,$(PKGS))

bench-deps:
	@$(call install,$(BENCH_PKGS))

define install
	missing=$$(for p in $(1); do \
	    dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed' || echo $$p; \
	  done); \
	if [ -n "$$missing" ]; then \
	  echo "installing:" $$missing; \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq $$missing; \
	fi
endef

build: deps
	cmake -S . -B $(BUILD) -DPARKE_WERROR=ON $(CMAKE_FLAGS) >/dev/null
	cmake --build $(BUILD) -j$(JOBS)

asan: deps
	cmake -S . -B $(ASAN) -DPARKE_WERROR=ON -DPARKE_SANITIZE=ON -DCMAKE_BUILD_TYPE=Debug $(CMAKE_FLAGS) >/dev/null
	cmake --build $(ASAN) -j$(JOBS)

# Every test runs twice: optimised (what users run) and under ASan + UBSan.
test: build asan
	ctest --test-dir $(BUILD) --output-on-failure -j$(JOBS)
	ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 LSAN_OPTIONS=suppressions=$(CURDIR)/tests/lsan.supp \
	  ctest --test-dir $(ASAN) --output-on-failure -j$(JOBS)

demo: build
	bash samples/demo.sh $(BUILD)/bin

bench: build bench-deps
	bash tests/bench/run.sh $(BUILD)

fuzz: deps
	CC=clang cmake -S . -B build/fuzz -DPARKE_FUZZ=ON -DPARKE_SANITIZE=ON $(CMAKE_FLAGS) >/dev/null
	cmake --build build/fuzz -j$(JOBS)

clean:
	rm -rf $(BUILD)
