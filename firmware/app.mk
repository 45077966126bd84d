# firmware/app/ — the control cycle (boot, enable, moves, safe stop) and the
# moves-file parser. The programs and tests that link it are in
# hal/primo_ctrl.mk (they need the source lists of the other fragments).
APP_SRC := firmware/app/app.c firmware/app/moves.c firmware/app/text.c
