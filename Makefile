# primo — top-level build.
#
#   make          build the host binaries into build/bin
#   make test     set up the host (apt, .venv) and run every test
#   make demo     set up, build and run the demo
#   make bench    run the benchmarks and print their figures
#   make soak     the OTG's random test on fresh seeds (SOAK_S=seconds)
#
#   V=1               show the commands (make -s: nothing but errors)
#   CROSS_COMPILE=    tool prefix for cross builds (e.g. arm-none-eabi-)
#   BUILD=build       build folder
#   OPT=-O2 -g        optimisation and debug flags (compile and link)
#   SANITIZE=address,undefined
#                     build with those sanitizers (-fsanitize=..., no recovery:
#                     the first report fails); default folder build/san, no -m32
#   make check-asan   the unit tests and the bus suites under ASan + UBSan

.DEFAULT_GOAL := all
SANITIZE ?=
ifneq ($(SANITIZE),)
BUILD ?= build/san
else
BUILD ?= build
endif
CROSS_COMPILE ?=
CC := $(CROSS_COMPILE)gcc
CXX := $(CROSS_COMPILE)g++

ifeq ($(V),1)
  Q :=
  say := @:
else ifneq ($(findstring s,$(firstword -$(MAKEFLAGS))),)
  Q := @
  say := @:
else
  Q := @
  say := @printf '  %-5s %s\n'
endif

BIN := $(BUILD)/bin
TBIN := $(BUILD)/tests
OBJ := $(BUILD)/obj
OBJ32 := $(BUILD)/obj32

OPT ?= -O2 -g
ifneq ($(SANITIZE),)
SAN_FLAGS := -fsanitize=$(SANITIZE) -fno-sanitize-recover=all -fno-omit-frame-pointer
endif
WARN := -Wall -Wextra -Wpedantic -Werror -Wshadow -Wconversion -Wsign-conversion \
	-Wdouble-promotion -Wstrict-prototypes -Wmissing-prototypes -Wundef \
	-Wcast-qual -Wvla -Wformat=2 -Wnull-dereference
CPPFLAGS_ALL := -MMD -MP -Ifirmware/include -Ihal/include -Ifieldbus_sim/include
CFLAGS_ALL := -std=c99 $(WARN) $(OPT) $(SAN_FLAGS) -ffunction-sections -fdata-sections
CXXFLAGS_ALL := -std=c++17 -Wall -Wextra -Wpedantic -Werror -Wshadow -Wconversion $(OPT) $(SAN_FLAGS) \
	-ffunction-sections -fdata-sections
LDFLAGS_ALL := -Wl,--gc-sections $(OPT) $(SAN_FLAGS)

# Firmware tests are also built with -m32 (Cortex-M is 32-bit) where the
# host has a 32-bit libc and cmocka; with SSE2 doubles, as the Cortex-M7's
# FPv5-D16 computes them (IEEE double, no x87 excess precision).
M32 := -m32 -msse2 -mfpmath=sse
ifeq ($(CROSS_COMPILE)$(SANITIZE),)
HAVE_M32 := $(shell printf 'int main(void){return 0;}' | $(CC) -m32 -x c - -o /dev/null -lcmocka 2>/dev/null && echo 1)
endif

# Per-folder flags: Linux host code (not firmware) may use POSIX/GNU APIs.
HOST_CPPFLAGS := -D_GNU_SOURCE

BINS :=
CTESTS :=

$(OBJ)/%.o: %.c
	$(say) CC $@
	@mkdir -p $(@D)
	$(Q)$(CC) $(CPPFLAGS_ALL) $(EXTRA_CPPFLAGS) $(CFLAGS_ALL) -c $< -o $@

$(OBJ32)/%.o: %.c
	$(say) CC32 $@
	@mkdir -p $(@D)
	$(Q)$(CC) $(M32) $(CPPFLAGS_ALL) $(EXTRA_CPPFLAGS) $(CFLAGS_ALL) -c $< -o $@

$(OBJ)/%.o: %.cpp
	$(say) CXX $@
	@mkdir -p $(@D)
	$(Q)$(CXX) $(CPPFLAGS_ALL) $(EXTRA_CPPFLAGS) $(CXXFLAGS_ALL) -c $< -o $@

# $(call objs,SOURCES) / $(call objs32,SOURCES)
objs = $(patsubst %.cpp,$(OBJ)/%.o,$(patsubst %.c,$(OBJ)/%.o,$(1)))
objs32 = $(patsubst %.c,$(OBJ32)/%.o,$(1))

# $(eval $(call c_program,OUTPUT,SOURCES,LIBS)) — link a C program
define c_program
$(1): $(call objs,$(2))
	$$(say) LD $$@
	@mkdir -p $$(@D)
	$$(Q)$$(CC) $$(LDFLAGS_ALL) $$^ -o $$@ $(3)
endef

# $(eval $(call cxx_program,OUTPUT,SOURCES,LIBS)) — link a C++ program
define cxx_program
$(1): $(call objs,$(2))
	$$(say) LD $$@
	@mkdir -p $$(@D)
	$$(Q)$$(CXX) $$(LDFLAGS_ALL) $$^ -o $$@ $(3)
endef

# $(eval $(call c_test,NAME,SOURCES,LIBS)) — cmocka test build/tests/NAME
define c_test
$(call c_program,$(TBIN)/$(1),$(2),-lcmocka $(3))
CTESTS += $(TBIN)/$(1)
endef

# $(eval $(call cxx_test,NAME,SOURCES,LIBS)) — cmocka test with C++ sources
define cxx_test
$(call cxx_program,$(TBIN)/$(1),$(2),-lcmocka $(3))
CTESTS += $(TBIN)/$(1)
endef

# $(eval $(call fw_test,NAME,SOURCES,LIBS)) — firmware test, native and -m32
define fw_test
$(call c_test,$(1),$(2),$(3))
ifeq ($(HAVE_M32),1)
$(TBIN)/m32/$(1): $(call objs32,$(2))
	$$(say) LD32 $$@
	@mkdir -p $$(@D)
	$$(Q)$$(CC) $$(M32) $$(LDFLAGS_ALL) $$^ -o $$@ -lcmocka $(3)
CTESTS += $(TBIN)/m32/$(1)
endif
endef

# Fragments in dependency order (a later one may use the source lists of an
# earlier one: FW_COMMON_SRC, OTG_SRC, HAL_SRC, ...).
include $(foreach d,firmware hal fieldbus_sim plant tools tests,$(sort $(wildcard $(d)/*.mk)))
# Cross targets (TARGET=cortex-m7, TARGET=aarch64-linux) and their host side.
include mk/target.mk

.PHONY: all tests setup test test-run bench bench-run demo clean check-asan soak soak-bins

all: $(BINS)

tests: all $(CTESTS)

setup:
	$(Q)tools/bootstrap.sh

# The recursive make re-reads this file after set-up, so HAVE_M32 and the
# like see the packages that set-up has just installed.
test: setup
	$(Q)$(MAKE) --no-print-directory tests
	$(Q)BUILD=$(BUILD) tests/run-tests.sh

bench: setup
	$(Q)$(MAKE) --no-print-directory tests
	$(Q)BUILD=$(BUILD) tests/run-bench.sh

# SOAK_BINS: tools/otg_solve.mk
soak: setup
	$(Q)$(MAKE) --no-print-directory soak-bins
	$(Q)BUILD=$(BUILD) tests/otg/soak.sh

soak-bins: $(SOAK_BINS)

# make demo SWITCHING=naive: the MP nets also with the naive switcher (tools/demo.sh)
SWITCHING ?=
demo: setup
	$(Q)$(MAKE) --no-print-directory all
	$(Q)BUILD=$(BUILD) SWITCHING=$(SWITCHING) tools/demo.sh

# The sanitizer build in its own folder, then the unit tests, the hub's and
# the HAL's suites and the plant fuzz run with it (tests/suites/50-asan.sh
# runs this from make test).
# The arm's and the integrated plant's own unit tests are left out (the
# fuzz drives the whole plant; their sanitizer build takes longest).
ASAN_TARGETS = bin/primo-bus bin/primo-can tests/contract/test_bus_hub tests/contract/test_can_contract \
	tests/test_hal_can tests/test_can_text tests/test_simbus_wire tests/test_bittime tests/test_hub_stats \
	tests/test_err tests/test_otg tests/test_otg_poly tests/test_otg_random tests/test_plant_fuzz \
	tests/test_plant_canopen_od tests/test_plant_canopen_sdo tests/test_plant_canopen_pdo \
	tests/test_plant_canopen_nmt tests/test_plant_drive_fsm tests/test_plant_drive_objects
check-asan: setup
	$(Q)$(MAKE) --no-print-directory SANITIZE=address,undefined BUILD=$(BUILD)/asan \
		$(addprefix $(BUILD)/asan/,$(ASAN_TARGETS))
	$(Q)BUILD=$(BUILD)/asan tests/check-asan.sh

clean:
	rm -rf $(BUILD)

-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)
