# firmware/mp/ — Manipulation Primitives as data: the MP file's bounded
# parser, the termination-condition compiler and evaluator, MP nets (C99, no
# heap). It uses firmware/app/text.c (in APP_SRC) for numbers and messages:
# a program that links MP_SRC without APP_SRC adds MP_TEXT_SRC.
MP_SRC := firmware/mp/mp_parse.c firmware/mp/mp_eval.c
MP_TEXT_SRC := firmware/app/text.c

# unit tests through the public API (native and -m32)
$(OBJ)/tests/mp/test_mp.o $(OBJ32)/tests/mp/test_mp.o: EXTRA_CPPFLAGS := -DPRIMO_SOURCE_DIR='"$(CURDIR)"'
$(eval $(call fw_test,test_mp,tests/mp/test_mp.c $(MP_SRC) $(MP_TEXT_SRC) $(FW_COMMON_SRC),-lm))
