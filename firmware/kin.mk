# firmware/kin/ — frames, forward kinematics, Jacobian and inverse kinematics
# of the arm (C99, no heap, no state). The arm comes from the table that
# gen-kin generates from plant/robot/rx60.urdf (plant/arm.mk), so the kin
# objects depend on it and see $(BUILD)/gen.
KIN_SRC := firmware/kin/kin_frame.c firmware/kin/kin_model.c firmware/kin/kin_ik.c
KIN_TABLE := $(BUILD)/gen/primo/kin_table.h

$(OBJ)/firmware/kin/%.o $(OBJ32)/firmware/kin/%.o: EXTRA_CPPFLAGS := -I$(BUILD)/gen
$(call objs,$(KIN_SRC)) $(call objs32,$(KIN_SRC)): $(KIN_TABLE)

# unit tests through the public API (native and -m32)
$(OBJ)/tests/kin/test_kin.o $(OBJ32)/tests/kin/test_kin.o: EXTRA_CPPFLAGS := -Itests/otg
$(eval $(call fw_test,test_kin,tests/kin/test_kin.c $(KIN_SRC) $(FW_COMMON_SRC),-lm))

# the cross-check against the plant's independent Eigen kinematics (the URDF
# parsed at run time). plant/arm.mk is read after this file, so its source
# list is spelled out here (the part gen-kin links too) and its flags are
# taken late (=).
KIN_PLANT_SRC := plant/arm/urdf.cpp plant/arm/kinematics.cpp
$(OBJ)/tests/kin/test_kin_eigen.o: EXTRA_CPPFLAGS = $(PLANT_ARM_CPPFLAGS) -DPRIMO_SOURCE_DIR='"$(CURDIR)"'
$(eval $(call cxx_test,test_kin_eigen,tests/kin/test_kin_eigen.cpp $(KIN_SRC) $(FW_COMMON_SRC) $(KIN_PLANT_SRC),-ltinyxml2 -lm))

# benchmark (tests/bench/45-kin.sh): prints figures only
$(OBJ)/tests/kin/bench_kin.o: EXTRA_CPPFLAGS := $(HOST_CPPFLAGS) -Itests/otg
$(eval $(call c_program,$(TBIN)/bench/kin_bench,tests/kin/bench_kin.c $(KIN_SRC) $(FW_COMMON_SRC),-lm))
CTESTS += $(TBIN)/bench/kin_bench
