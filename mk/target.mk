# mk/target.mk — cross targets, included by the top-level Makefile after every
# fragment (so every source list is known).
#
#   make TARGET=cortex-m7       the firmware for a Cortex-M7 with FPv5-D16
#                               (arm-none-eabi-), the board layer hal/cortex-m/,
#                               programs for qemu -M mps2-an500 -semihosting
#   make TARGET=aarch64-linux   the Linux programs for aarch64 (aarch64-linux-gnu-)
#   CROSS_COMPILE=prefix-       another tool chain (as in kbuild); host tools
#                               built on the way stay on the host's gcc
#
# Each target builds into $(BUILD)/<target>/. The firmware is every source
# list below that a fragment defines: a new module joins by its list.
# Without TARGET this file adds the host side: primo-slcan (the SLCAN bridge)
# and the host reference programs of tests/target/.

TARGETS := cortex-m7 aarch64-linux
comma := ,
TARGET_FW_LISTS := FW_COMMON_SRC OTG_SRC KIN_SRC CTRL_SRC MP_SRC FIELDBUS_SRC APP_SRC
TARGET_FW_SRC := $(sort $(foreach v,$(TARGET_FW_LISTS),$($(v))))
# the Cortex-M board layer (hal/cortex-m/cm_board.h) with the SLCAN codec
BOARD_CM_SRC := hal/cortex-m/startup.c hal/cortex-m/semihost.c hal/cortex-m/systick.c \
	hal/cortex-m/uart_cmsdk.c hal/cortex-m/can_slcan.c hal/slcan.c
OTG_VEC_SRC := tests/target/otg_vec_run.c
# the OTG vectors again with one implementation of acos/cos/sin/cbrt on every
# target (tests/target/libm_same.c): then the results must be bit-identical
LIBM_SAME_WRAP := -Wl,--wrap=acos,--wrap=cos,--wrap=sin,--wrap=sincos,--wrap=cbrt

ifeq ($(TARGET),)
# ---------------------------------------------------------------- host side
$(OBJ)/hal/tools/primo_slcan.o: EXTRA_CPPFLAGS := $(HOST_CPPFLAGS)
$(eval $(call c_program,$(BIN)/primo-slcan,hal/tools/primo_slcan.c hal/slcan.c $(HAL_SRC) $(FW_COMMON_SRC)))
BINS += $(BIN)/primo-slcan

# the SLCAN codec and the board's SLCAN driver (over a fake UART), on the host
$(OBJ)/tests/target/%.o: EXTRA_CPPFLAGS := -Ihal/cortex-m -Itests/otg -Itools/otg_solve
$(eval $(call c_test,test_slcan,tests/target/test_slcan.c tests/target/fake_uart.c \
	hal/cortex-m/can_slcan.c hal/slcan.c))

# the host's side of the target vectors: generator (test_otg_random's own),
# reference run and comparison
ifneq ($(strip $(OTG_SRC)),)
$(eval $(call c_program,$(TBIN)/target/otg_vectors,tests/target/otg_vec_host.c $(OTG_VEC_SRC) \
	tools/otg_solve/problem.c tools/otg_solve/json.c $(OTG_SRC) $(FW_COMMON_SRC),-lcmocka -lm))
CTESTS += $(TBIN)/target/otg_vectors
$(eval $(call c_program,$(TBIN)/target/otg_vectors_same,tests/target/otg_vec_host.c $(OTG_VEC_SRC) \
	tests/target/libm_same.c tools/otg_solve/problem.c tools/otg_solve/json.c $(OTG_SRC) $(FW_COMMON_SRC), \
	-lcmocka -lm $(LIBM_SAME_WRAP)))
CTESTS += $(TBIN)/target/otg_vectors_same
endif

else
# ---------------------------------------------------------------- a target
ifeq ($(filter $(TARGET),$(TARGETS)),)
$(error unknown TARGET "$(TARGET)" (expected one of: $(TARGETS)))
endif

TDIR := $(BUILD)/$(TARGET)
TOBJ := $(TDIR)/obj
# Host tools needed on the way (generated headers) use the host's compiler.
CC := gcc
CXX := g++

ifeq ($(TARGET),cortex-m7)
TARGET_PREFIX_DEFAULT := arm-none-eabi-
TARGET_ARCH_FLAGS := -mcpu=cortex-m7 -mfpu=fpv5-d16 -mfloat-abi=hard -mthumb
# no errno on the target: sqrt() is one VSQRT.F64
TARGET_CFLAGS := -fno-math-errno
TARGET_CPPFLAGS := -Ihal/cortex-m
else
TARGET_PREFIX_DEFAULT := aarch64-linux-gnu-
TARGET_ARCH_FLAGS :=
TARGET_CFLAGS :=
TARGET_CPPFLAGS := $(HOST_CPPFLAGS) -Ifieldbus_sim/include
endif

ifeq ($(origin CROSS_COMPILE),file)
TARGET_PREFIX := $(TARGET_PREFIX_DEFAULT)
else
TARGET_PREFIX := $(CROSS_COMPILE)
endif
TCC := $(TARGET_PREFIX)gcc
TAR := $(TARGET_PREFIX)ar

# The host's C flags, and on every target: no contraction of a*b+c into an
# FMA (the host's -std=c99 already implies it), so results compare with the
# host's bit for bit; the stack use and the call graph of every function.
TCFLAGS := $(CFLAGS_ALL) $(TARGET_ARCH_FLAGS) -ffp-contract=off $(TARGET_CFLAGS) \
	-fstack-usage -fcallgraph-info=su
TCPPFLAGS := -MMD -MP -Ifirmware/include -Ihal/include -I$(BUILD)/gen $(TARGET_CPPFLAGS)

$(TOBJ)/%.o: %.c
	$(say) CC $@
	@mkdir -p $(@D)
	$(Q)$(TCC) $(TCPPFLAGS) $(TEXTRA_CPPFLAGS) $(TCFLAGS) -c $< -o $@

tobjs = $(patsubst %.c,$(TOBJ)/%.o,$(1))
TFW_OBJS := $(call tobjs,$(TARGET_FW_SRC))
# generated headers the firmware includes (the kinematics table, and any a
# fragment names in FW_GENERATED), made first with the host's tools
$(TFW_OBJS): | $(KIN_TABLE) $(FW_GENERATED)

$(TDIR)/libprimo-fw.a: $(TFW_OBJS)
	$(say) AR $@
	@rm -f $@
	$(Q)$(TAR) rcs $@ $^

TARGET_OUT := $(TDIR)/libprimo-fw.a
$(TOBJ)/tests/target/%.o: TEXTRA_CPPFLAGS := -Itests/target

ifeq ($(TARGET),cortex-m7)
# ---- Cortex-M7 (mps2-an500): bare metal, newlib's libm and mem*, no syscalls:
# a call that needs one (malloc -> sbrk, printf -> write) does not link.
CM_LDSCRIPT := hal/cortex-m/mps2-an500.ld
CM_LDFLAGS := $(TARGET_ARCH_FLAGS) -nostartfiles -T $(CM_LDSCRIPT) -Wl,--gc-sections \
	-Wl,--no-warn-rwx-segments
CM_LIBS := -Wl,--start-group -lm -lc -lgcc -Wl,--end-group

# $(eval $(call cm_program,NAME,SOURCES[,LDFLAGS])) — $(TDIR)/NAME.elf with the board and the firmware
define cm_program
$(TDIR)/$(1).elf: $(call tobjs,$(2) $(BOARD_CM_SRC)) $(TDIR)/libprimo-fw.a $(CM_LDSCRIPT)
	$$(say) LD $$@
	$$(Q)$$(TCC) $$(CM_LDFLAGS) $(3) -Wl,-Map=$$(@:.elf=.map) $$(filter %.o %.a,$$^) $$(CM_LIBS) -o $$@
TARGET_OUT += $(TDIR)/$(1).elf
endef

# the OTG test vectors (tests/target/otg_vec_m7.c), the SLCAN echo, and the
# firmware image (CM7_FW_MAIN: the control cycle's board main)
CM7_FW_MAIN ?= tests/target/fw_main_m7.c
$(eval $(call cm_program,otg_vectors,tests/target/otg_vec_m7.c $(OTG_VEC_SRC)))
$(eval $(call cm_program,otg_vectors_same,tests/target/otg_vec_m7.c $(OTG_VEC_SRC) tests/target/libm_same.c,$(LIBM_SAME_WRAP)))
$(eval $(call cm_program,can_echo,tests/target/can_echo_m7.c))
$(eval $(call cm_program,primo-fw,$(CM7_FW_MAIN)))
# the controller (firmware/app) over the SLCAN link, when the app is there;
# it does not fit the 64 KiB RAM budget (size-report.sh says by how much),
# so it links with 128 KiB of the board's RAM and a 32 KiB stack
ifneq ($(strip $(APP_SRC)),)
$(eval $(call cm_program,ctrl_m7,tests/target/ctrl_m7.c,-Wl$(comma)--defsym=CM_RAM_LENGTH=128K$(comma)--defsym=CM_STACK_MIN=32K))
endif

# ---- the MP controller: firmware/app running an MP net, in the 64 KiB RAM
# budget. The net is parsed at build time on the host by the firmware's own
# parser (hal/cortex-m/mp_flash) and linked into flash as a const mp_net_t:
# no RAM for the net (30 KB with the parser's pools) nor for its text, no
# recursive parser on the target. Its objects are built apart ($(TDIR)/obj-ctrl)
# with the sizes of a 6-axis controller: the OTG's DOFs (OTG_MAX_DOF 6: the
# OTG's work area on the stack and every trajectory a quarter smaller) and
# the run-time pools of lambda's filters (CM7_MP_AVG_POOL avg samples,
# CM7_MP_MAX_FILTERS filters); mp_flash refuses a net that needs more, with
# its line and column. One image per net: $(TDIR)/ctrl_m7_NET.elf for
# each NET.mp of CM7_MP_NETS.
ifneq ($(strip $(APP_SRC) $(CTRL_SRC) $(MP_SRC)),)
CM7_MP_NETS ?= tools/mp/three_switches.mp tools/mp/conveyor.mp
CM7_MP_AVG_POOL ?= 256
CM7_MP_MAX_FILTERS ?= 16
CM7_CTRL_DEFS := -DOTG_MAX_DOF=6 -DMP_AVG_POOL=$(CM7_MP_AVG_POOL) -DMP_MAX_FILTERS=$(CM7_MP_MAX_FILTERS) -DCM7_MP_NET
TCOBJ := $(TDIR)/obj-ctrl
$(TCOBJ)/%.o: %.c
	$(say) CC $@
	@mkdir -p $(@D)
	$(Q)$(TCC) $(TCPPFLAGS) -Itests/target $(CM7_CTRL_DEFS) $(TCFLAGS) -c $< -o $@
tcobjs = $(patsubst %.c,$(TCOBJ)/%.o,$(1))
$(call tcobjs,$(TARGET_FW_SRC)): | $(KIN_TABLE) $(FW_GENERATED)

$(TDIR)/host/mp_flash: hal/cortex-m/mp_flash.c hal/cortex-m/cm_mp_net.h $(MP_SRC) $(MP_TEXT_SRC) $(FW_COMMON_SRC)
	$(say) HOSTCC $@
	@mkdir -p $(@D)
	$(Q)$(CC) -std=c99 $(WARN) -O2 -Ifirmware/include -Ihal/cortex-m -DCM_MP_AVG_POOL=$(CM7_MP_AVG_POOL) \
		-DCM_MP_MAX_FILTERS=$(CM7_MP_MAX_FILTERS) $(filter %.c,$^) -o $@ -lm
TARGET_OUT += $(TDIR)/host/mp_flash

# $(eval $(call cm_mp_image,NET,FILE.mp))
define cm_mp_image
$(TDIR)/mp/$(1).c: $(2) $(TDIR)/host/mp_flash
	$$(say) MPNET $$@
	@mkdir -p $$(@D)
	$$(Q)$(TDIR)/host/mp_flash $(2) $$@
$(TCOBJ)/mp/$(1).o: $(TDIR)/mp/$(1).c
	$$(say) CC $$@
	@mkdir -p $$(@D)
	$$(Q)$$(TCC) $$(TCPPFLAGS) $$(CM7_CTRL_DEFS) $$(TCFLAGS) -c $$< -o $$@
$(TDIR)/ctrl_m7_$(1).elf: $(call tcobjs,tests/target/ctrl_m7.c $(BOARD_CM_SRC) $(TARGET_FW_SRC)) $(TCOBJ)/mp/$(1).o $(CM_LDSCRIPT)
	$$(say) LD $$@
	$$(Q)$$(TCC) $$(CM_LDFLAGS) -Wl,--defsym=CM_STACK_MIN=$(CM7_CTRL_STACK) -Wl,-Map=$$(@:.elf=.map) $(CM7_OTG_WRAP) \
		$$(filter %.o,$$^) $$(CM_LIBS) -o $$@
TARGET_OUT += $(TDIR)/ctrl_m7_$(1).elf
endef
# ctrl_m7.c counts the OTG's ticks of a cycle around the two calls mpc makes
CM7_OTG_WRAP := -Wl,--wrap=otg_calculate -Wl,--wrap=otg_cycle
# the stack the linker must leave at least (the static bound of
# tests/target/ctrl_m7.c:main in obj-ctrl, stack_depth.py, rounded up)
CM7_CTRL_STACK ?= 20K
$(foreach f,$(CM7_MP_NETS),$(eval $(call cm_mp_image,$(basename $(notdir $(f))),$(f))))
endif

else
# ---- aarch64 Linux: static programs, run with qemu-aarch64-static
# the HAL's Linux backends, the vector runner, primo-can, and primo-ctrl
# (hal/primo_ctrl.mk: its board CTRL_BOARD_SRC, its firmware CTRL_FW_SRC)
define lx_program
$(TDIR)/bin/$(1): $(call tobjs,$(2))
	$$(say) LD $$@
	@mkdir -p $$(@D)
	$$(Q)$$(TCC) -static $$(LDFLAGS_ALL) $$^ -o $$@ $(3)
TARGET_OUT += $(TDIR)/bin/$(1)
endef
$(eval $(call lx_program,otg_vectors,tests/target/otg_vec_stdio.c $(OTG_VEC_SRC) $(OTG_SRC) $(FW_COMMON_SRC),-lm))
$(eval $(call lx_program,otg_vectors_same,tests/target/otg_vec_stdio.c $(OTG_VEC_SRC) tests/target/libm_same.c \
	$(OTG_SRC) $(FW_COMMON_SRC),-lm $(LIBM_SAME_WRAP)))
$(eval $(call lx_program,primo-can,hal/tools/primo_can.c $(HAL_SRC) $(FW_COMMON_SRC)))
ifneq ($(strip $(CTRL_BOARD_SRC)),)
$(eval $(call lx_program,primo-ctrl,$(CTRL_BOARD_SRC) $(CTRL_FW_SRC) $(HAL_SRC),-lm))
endif
endif

# `make TARGET=...` builds the target's outputs instead of the host's
BINS := $(TARGET_OUT)
CTESTS :=
endif

# ---------------------------------------------------------------- firmware vectors
# The kinematics, MP and CANopen master vectors (tests/target/fw_vec.h): one
# program per build — the host's reference $(TBIN)/target/fw_vectors, the
# M7's $(BUILD)/cortex-m7/fw_vectors.elf, aarch64's
# $(BUILD)/aarch64-linux/bin/fw_vectors — compared by
# tests/target/fw_vec_cmp.py. The MP texts are compiled in from
# $(MP_VEC_TEXTS_H), made from the example nets and the parser's corpus.
FW_VEC_SRC := tests/target/fw_vec_out.c tests/target/kin_vec.c tests/target/mp_vec.c tests/target/co_vec.c
FW_VEC_FW := $(KIN_SRC) $(MP_SRC) $(MP_TEXT_SRC) $(FIELDBUS_SRC) $(FW_COMMON_SRC)
MP_VEC_TEXTS := $(sort $(wildcard tools/mp/*.mp)) $(sort $(wildcard tests/mp/corpus/*.mp))
MP_VEC_TEXTS_H := $(BUILD)/gen/mp_vec_texts.h
# fw_vectors_same: with tests/target/libm_same.c's transcendentals on every
# build (the kinematics also call atan2 and hypot): bit-identical results
FW_LIBM_SAME_WRAP := $(LIBM_SAME_WRAP),--wrap=atan2,--wrap=hypot

$(MP_VEC_TEXTS_H): $(MP_VEC_TEXTS) mk/target.mk
	$(say) GEN $@
	@mkdir -p $(@D)
	$(Q){ echo '/* generated by mk/target.mk from $(MP_VEC_TEXTS) */'; \
	  echo '#include <stddef.h>'; k=0; \
	  for f in $(MP_VEC_TEXTS); do \
	    echo "static const unsigned char mp_vec_text_$$k[] = {"; \
	    od -An -v -tx1 "$$f" | sed 's/ *\([0-9a-f][0-9a-f]\)/0x\1,/g'; echo '0 };'; k=$$((k + 1)); \
	  done; \
	  echo 'static const struct { const char *name; const unsigned char *text; size_t len; } mp_vec_texts[] = {'; k=0; \
	  for f in $(MP_VEC_TEXTS); do \
	    echo "{ \"$$f\", mp_vec_text_$$k, sizeof mp_vec_text_$$k - 1 },"; k=$$((k + 1)); \
	  done; \
	  echo '};'; echo "#define MP_VEC_N_TEXTS $$k"; } > $@.tmp && mv $@.tmp $@

ifeq ($(TARGET),)
$(call objs,$(FW_VEC_SRC) tests/target/fw_vec_stdio.c): EXTRA_CPPFLAGS := -I$(BUILD)/gen -Itests/target
$(OBJ)/tests/target/mp_vec.o: $(MP_VEC_TEXTS_H)
$(OBJ)/tests/target/kin_vec.o: $(KIN_TABLE)
$(eval $(call c_program,$(TBIN)/target/fw_vectors,tests/target/fw_vec_stdio.c $(FW_VEC_SRC) $(FW_VEC_FW),-lm))
$(eval $(call c_program,$(TBIN)/target/fw_vectors_same,tests/target/fw_vec_stdio.c $(FW_VEC_SRC) \
	tests/target/libm_same.c $(FW_VEC_FW),-lm $(FW_LIBM_SAME_WRAP)))
CTESTS += $(TBIN)/target/fw_vectors $(TBIN)/target/fw_vectors_same
else
$(TOBJ)/tests/target/mp_vec.o: $(MP_VEC_TEXTS_H)
$(call tobjs,$(FW_VEC_SRC)): | $(KIN_TABLE)
ifeq ($(TARGET),cortex-m7)
# mp_net_t, mp_state_t and co_master_t side by side: 256 KiB of the board's RAM
$(eval $(call cm_program,fw_vectors,tests/target/fw_vec_m7.c $(FW_VEC_SRC),-Wl$(comma)--defsym=CM_RAM_LENGTH=256K))
$(eval $(call cm_program,fw_vectors_same,tests/target/fw_vec_m7.c $(FW_VEC_SRC) tests/target/libm_same.c, \
	-Wl$(comma)--defsym=CM_RAM_LENGTH=256K $(FW_LIBM_SAME_WRAP)))
BINS += $(TDIR)/fw_vectors.elf $(TDIR)/fw_vectors_same.elf
else
$(eval $(call lx_program,fw_vectors,tests/target/fw_vec_stdio.c $(FW_VEC_SRC) $(FW_VEC_FW),-lm))
$(eval $(call lx_program,fw_vectors_same,tests/target/fw_vec_stdio.c $(FW_VEC_SRC) tests/target/libm_same.c \
	$(FW_VEC_FW),-lm $(FW_LIBM_SAME_WRAP)))
BINS += $(TDIR)/bin/fw_vectors $(TDIR)/bin/fw_vectors_same
endif
endif
