# primo-ctrl — the controller firmware (firmware/app + ctrl + mp + kin + fieldbus + otg)
# on a Linux host: hal/linux/primo_ctrl.c is the board's main loop,
# hal/linux/board.c its time and real-time services. Read after firmware/*.mk
# and hal/hal.mk (sorted include), so every source list is defined here.
CTRL_FW_SRC := $(APP_SRC) $(CTRL_SRC) $(MP_SRC) $(KIN_SRC) $(FIELDBUS_SRC) $(OTG_SRC) $(FW_COMMON_SRC)
CTRL_BOARD_SRC := hal/linux/primo_ctrl.c hal/linux/board.c

$(eval $(call c_program,$(BIN)/primo-ctrl,$(CTRL_BOARD_SRC) $(CTRL_FW_SRC) $(HAL_SRC),-lm))
BINS += $(BIN)/primo-ctrl

# the moves parser and the cycle's unit tests (native and -m32)
$(eval $(call fw_test,test_app_moves,tests/app/test_app_moves.c $(CTRL_FW_SRC),-lm))

# the MP controller in closed loop with a kinematic plant (native and -m32)
# (--wrap: the test makes plans fail, as a rare input can, to see the fallback handled)
$(eval $(call fw_test,test_mpc,tests/ctrl/test_mpc.c $(CTRL_SRC) $(MP_SRC) $(KIN_SRC) $(OTG_SRC) $(APP_SRC) $(FW_COMMON_SRC),-lm -Wl$$(comma)--wrap=otg_calculate))

# benchmark (tests/bench/48-ctrl.sh): the board's wake-up latency
$(OBJ)/tests/ctrl/bench_wakeup.o: EXTRA_CPPFLAGS := $(HOST_CPPFLAGS)
$(eval $(call c_program,$(TBIN)/bench/ctrl_wakeup_bench,tests/ctrl/bench_wakeup.c hal/linux/board.c))
CTESTS += $(TBIN)/bench/ctrl_wakeup_bench
