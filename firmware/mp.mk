# firmware/mp/ — Manipulation Primitives as data: the MP file's bounded
# parser, the termination-condition compiler and evaluator, MP nets (C99, no
# heap). It uses firmware/app/text.c (in APP_SRC) for numbers and messages:
# a program that links MP_SRC without APP_SRC adds MP_TEXT_SRC.
MP_SRC := firmware/mp/mp_parse.c firmware/mp/mp_eval.c
MP_TEXT_SRC := firmware/app/text.c

# unit tests through the public API (native and -m32)
$(OBJ)/tests/mp/test_mp.o $(OBJ32)/tests/mp/test_mp.o: EXTRA_CPPFLAGS := -DPRIMO_SOURCE_DIR='"$(CURDIR)"'
$(eval $(call fw_test,test_mp,tests/mp/test_mp.c $(MP_SRC) $(MP_TEXT_SRC) $(FW_COMMON_SRC),-lm))

# The parser under fuzzing (tests/mp/fuzz_mp.c). build/tests/test_mp_fuzz is
# the plain driver built with the system gcc and ASan + UBSan: `make test`
# replays tests/mp/corpus and the examples and runs 3000 seeded mutations.
# `make fuzz` runs libFuzzer for FUZZ_SECONDS when clang is installed
# (Debian 12: clang and libclang-rt-14-dev), else the driver for FUZZ_CASES.
MP_SAN := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
MP_FUZZ_SRC := tests/mp/fuzz_mp.c $(MP_SRC) $(MP_TEXT_SRC) $(FW_COMMON_SRC)
OBJ_SAN := $(BUILD)/obj-san
FUZZ_SECONDS ?= 300
FUZZ_CASES ?= 1000000

$(OBJ_SAN)/%.o: %.c
	$(say) CCSAN $@
	@mkdir -p $(@D)
	$(Q)$(CC) $(CPPFLAGS_ALL) $(HOST_CPPFLAGS) -DMP_FUZZ_DRIVER -DPRIMO_SOURCE_DIR='"$(CURDIR)"' \
		$(CFLAGS_ALL) $(MP_SAN) -c $< -o $@

$(TBIN)/test_mp_fuzz: $(patsubst %.c,$(OBJ_SAN)/%.o,$(MP_FUZZ_SRC))
	$(say) LD $@
	@mkdir -p $(@D)
	$(Q)$(CC) $(MP_SAN) $^ -o $@ -lm
CTESTS += $(TBIN)/test_mp_fuzz

$(BUILD)/fuzz/mp_libfuzzer: $(MP_FUZZ_SRC)
	$(say) CLANG $@
	@mkdir -p $(@D)
	$(Q)clang -std=c99 -g -O1 -Ifirmware/include -fsanitize=fuzzer,address,undefined \
		-fno-sanitize-recover=all $(MP_FUZZ_SRC) -o $@ -lm

.PHONY: fuzz
fuzz: $(TBIN)/test_mp_fuzz
	$(Q)if printf 'int LLVMFuzzerTestOneInput(const char *d, unsigned long n) { (void)d; (void)n; return 0; }\n' \
		| clang -fsanitize=fuzzer -x c - -o /dev/null 2>/dev/null; then \
		$(MAKE) --no-print-directory $(BUILD)/fuzz/mp_libfuzzer && \
		mkdir -p $(BUILD)/fuzz/corpus && cp tests/mp/corpus/* tests/mp/examples/* $(BUILD)/fuzz/corpus/ && \
		for f in tools/mp/*.mp; do cp -f $$f $(BUILD)/fuzz/corpus/tools-$${f##*/}; done && \
		cd $(BUILD)/fuzz && ./mp_libfuzzer -max_total_time=$(FUZZ_SECONDS) -max_len=4096 \
			-dict=$(CURDIR)/tests/mp/mp.dict corpus; \
	else \
		echo "fuzz: no clang with libFuzzer (Debian 12: apt-get install clang libclang-rt-14-dev): the replay driver, $(FUZZ_CASES) mutations"; \
		MP_FUZZ_CASES=$(FUZZ_CASES) MP_FUZZ_SEED=$${MP_FUZZ_SEED:-$$(date +%s)} $(TBIN)/test_mp_fuzz; \
	fi

# benchmark (tests/mp/bench-mp.sh): prints figures only
$(OBJ)/tests/mp/bench_mp.o: EXTRA_CPPFLAGS := $(HOST_CPPFLAGS) -DPRIMO_SOURCE_DIR='"$(CURDIR)"'
$(eval $(call c_program,$(TBIN)/bench/mp_bench,tests/mp/bench_mp.c $(MP_SRC) $(MP_TEXT_SRC) $(FW_COMMON_SRC),-lm))
CTESTS += $(TBIN)/bench/mp_bench
