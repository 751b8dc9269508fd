# OrchardScout: the whole set-up is `make demo` or `make test` on a fresh Debian 12 machine.
SHELL := /bin/bash
ROOT := $(abspath $(dir $(lastword $(MAKEFILE_LIST))))
OUTPUT ?= $(ROOT)/results/demo

.PHONY: all setup build test bench demo clean

all: build

setup:
	@bash $(ROOT)/scripts/setup.sh

build: setup
	@bash $(ROOT)/scripts/build.sh

test: build
	@bash -c 'source $(ROOT)/env.sh && /usr/bin/python3 $(ROOT)/scripts/run_tests.py'

bench: build
	@bash -c 'source $(ROOT)/env.sh && $(ROOT)/.venv/bin/python $(ROOT)/scripts/run_benchmarks.py'

demo: build
	@bash -c 'source $(ROOT)/env.sh && bash $(ROOT)/scripts/demo.sh "$(OUTPUT)"'

clean:
	rm -rf $(ROOT)/build $(ROOT)/devel $(ROOT)/install
