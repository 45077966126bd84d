# firmware/ctrl/ — the Manipulation Primitive controller: an MP net
# (firmware/mp) run inside the control cycle (signals, lambda, the selection
# matrix, the controllers through the OTG, the switches). primo-ctrl links it
# (hal/primo_ctrl.mk).
CTRL_SRC := firmware/ctrl/mpc.c
