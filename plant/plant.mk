# plant/main — primo-plant, the integrated plant: six CiA 402 drives
# (primo::drive on primo::co nodes), the ODE arm (primo::arm), an F/T and a
# distance sensor node (plant/main/plant.hpp), on any HAL CAN channel.
# Included after arm.mk, canopen.mk, drive.mk: their source lists are known.

PLANT_MAIN_SRC := plant/main/plant.cpp plant/main/cell.cpp
PLANT_ALL_SRC := $(PLANT_MAIN_SRC) $(PLANT_CO_SRC) $(PLANT_DRIVE_SRC) $(PLANT_ARM_SRC) $(HAL_SRC) $(FW_COMMON_SRC)
PLANT_ALL_LIBS := -lode -ltinyxml2 -lm
PLANT_MAIN_CPPFLAGS := $(HOST_CPPFLAGS) -Iplant -I/usr/include/eigen3

$(OBJ)/plant/main/%.o: EXTRA_CPPFLAGS := $(PLANT_MAIN_CPPFLAGS)
# primo-plant finds its default URDF and scene here, from any directory
$(OBJ)/plant/main/primo_plant.o: EXTRA_CPPFLAGS := $(PLANT_MAIN_CPPFLAGS) -DPRIMO_DATA_DIR='"$(CURDIR)/plant"'
$(OBJ)/tests/plant/main/%.o: EXTRA_CPPFLAGS := $(PLANT_MAIN_CPPFLAGS) -DPRIMO_SOURCE_DIR='"$(CURDIR)"'

$(eval $(call cxx_program,$(BIN)/primo-plant,plant/main/primo_plant.cpp $(PLANT_ALL_SRC),$(PLANT_ALL_LIBS)))
BINS += $(BIN)/primo-plant

# the integrated tests: the Plant class driven with frames, no bus
$(eval $(call cxx_test,test_plant_main,tests/plant/main/test_plant.cpp $(PLANT_ALL_SRC),$(PLANT_ALL_LIBS)))

# benchmark (tests/bench/40-plant.sh): real-time factor of the plant in lockstep
$(eval $(call cxx_program,$(TBIN)/bench/plant_bench,tests/plant/main/bench_plant.cpp $(PLANT_ALL_SRC),$(PLANT_ALL_LIBS)))
CTESTS += $(TBIN)/bench/plant_bench

# the cell soak's stand-in master (tests/suites/37-soak.sh), C over the HAL
$(OBJ)/tests/plant/soak_master.o: EXTRA_CPPFLAGS := $(HOST_CPPFLAGS)
$(eval $(call c_program,$(TBIN)/soak_master,tests/plant/soak_master.c $(HAL_SRC) $(FW_COMMON_SRC)))
CTESTS += $(TBIN)/soak_master

# random frames into the plant (also run under the sanitizers: make check-asan)
$(eval $(call cxx_test,test_plant_fuzz,tests/plant/main/test_plant_fuzz.cpp $(PLANT_ALL_SRC),$(PLANT_ALL_LIBS)))

# the cell of issue 9: I/O node 18 (gripper, conveyor), encoder node 19
$(eval $(call cxx_test,test_plant_cell,tests/plant/main/test_cell.cpp $(PLANT_ALL_SRC),$(PLANT_ALL_LIBS)))
