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
