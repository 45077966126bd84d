# firmware/otg/ — the On-Line Trajectory Generator (C99, no heap, no state).
OTG_SRC := firmware/otg/otg.c firmware/otg/otg_dof_util.c firmware/otg/otg_brake.c firmware/otg/otg_step1.c \
	firmware/otg/otg_step2.c firmware/otg/otg_poly.c

$(eval $(call fw_test,test_otg,tests/otg/test_otg_unit.c $(OTG_SRC) $(FW_COMMON_SRC),-lm))

# otg_poly.c — real roots of polynomials of degree <= 6 in an interval (the
# profile families): its unit test and benchmark (tests/bench/31-otg-poly.sh).
$(OBJ)/tests/otg/test_otg_poly.o $(OBJ32)/tests/otg/test_otg_poly.o: EXTRA_CPPFLAGS := -Ifirmware/otg
$(eval $(call fw_test,test_otg_poly,tests/otg/test_otg_poly.c firmware/otg/otg_poly.c $(FW_COMMON_SRC),-lm))

$(OBJ)/tests/otg/bench_otg_poly.o: EXTRA_CPPFLAGS := $(HOST_CPPFLAGS) -Ifirmware/otg
$(eval $(call c_program,$(TBIN)/bench/otg_poly_bench,tests/otg/bench_otg_poly.c firmware/otg/otg_poly.c,-lm))
CTESTS += $(TBIN)/bench/otg_poly_bench
