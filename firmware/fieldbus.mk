# firmware/fieldbus/ — the CANopen master (CiA 301 + CiA 402), C99, no heap.
# Read before firmware.mk and plant/ (sorted includes): err.c is named here
# directly, and the plant's source lists are expanded late (second expansion).
FIELDBUS_SRC := firmware/fieldbus/co_master.c firmware/fieldbus/co_text.c

# the master against the in-process primo::plant::Plant (C++, no bus)
$(OBJ)/tests/fieldbus/test_co_plant.o: EXTRA_CPPFLAGS = $(PLANT_MAIN_CPPFLAGS) -DPRIMO_SOURCE_DIR='"$(CURDIR)"'
.SECONDEXPANSION:
$(TBIN)/test_co_plant: $(call objs,tests/fieldbus/test_co_plant.cpp $(FIELDBUS_SRC)) $$(call objs,$$(PLANT_ALL_SRC))
	$(say) LD $@
	@mkdir -p $(@D)
	$(Q)$(CXX) $(LDFLAGS_ALL) $^ -o $@ -lcmocka $(PLANT_ALL_LIBS)
CTESTS += $(TBIN)/test_co_plant

# the master against scripted nodes (cmocka, native and -m32)
$(eval $(call fw_test,test_co_master,tests/fieldbus/test_co_master.c $(FIELDBUS_SRC) firmware/common/err.c,-lm))

# benchmark (tests/bench/46-fieldbus.sh): the master's cost per cycle
$(OBJ)/tests/fieldbus/bench_co_master.o: EXTRA_CPPFLAGS := $(HOST_CPPFLAGS)
$(eval $(call c_program,$(TBIN)/bench/co_master_bench,tests/fieldbus/bench_co_master.c $(FIELDBUS_SRC)))
CTESTS += $(TBIN)/bench/co_master_bench
