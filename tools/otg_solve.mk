# tools/otg_solve — otg-solve (JSON lines front end of firmware/otg), its
# JSON reader test, the randomized OTG property test and the OTG benchmark.
# OTG_SRC (firmware/otg.mk) lists the library sources; without it only the
# JSON reader test is built.

OTG_SOLVE_SRC := tools/otg_solve/otg_solve.c tools/otg_solve/problem.c tools/otg_solve/json.c

$(OBJ)/tools/%.o: EXTRA_CPPFLAGS := $(HOST_CPPFLAGS)
$(OBJ)/tests/otg/test_otg_json.o: EXTRA_CPPFLAGS := $(HOST_CPPFLAGS) -Itools/otg_solve
$(OBJ)/tests/otg/bench_otg.o: EXTRA_CPPFLAGS := $(HOST_CPPFLAGS)

$(eval $(call c_test,test_otg_json,tests/otg/test_otg_json.c tools/otg_solve/json.c))

ifneq ($(strip $(OTG_SRC)),)
$(eval $(call c_program,$(BIN)/otg-solve,$(OTG_SOLVE_SRC) $(OTG_SRC) $(FW_COMMON_SRC),-lm))
BINS += $(BIN)/otg-solve

# Randomized property test (seed/cases from OTG_RANDOM_SEED / OTG_RANDOM_CASES).
# (its replay mode reads otg-solve lines through tools/otg_solve/problem.c)
$(OBJ)/tests/otg/test_otg_random.o $(OBJ32)/tests/otg/test_otg_random.o: EXTRA_CPPFLAGS := -Itools/otg_solve
$(eval $(call fw_test,test_otg_random,tests/otg/test_otg_random.c tools/otg_solve/problem.c \
	tools/otg_solve/json.c $(OTG_SRC) $(FW_COMMON_SRC),-lm))

# make soak (tests/otg/soak.sh): the random test on fresh seeds.
SOAK_BINS := $(TBIN)/test_otg_random
ifeq ($(HAVE_M32),1)
SOAK_BINS += $(TBIN)/m32/test_otg_random
endif

# Benchmark (tests/bench/30-otg.sh): prints figures only.
$(eval $(call c_program,$(TBIN)/bench/otg_bench,tests/otg/bench_otg.c $(OTG_SRC) $(FW_COMMON_SRC),-lm))
CTESTS += $(TBIN)/bench/otg_bench
endif
