mp a
  frame rf=WF anc=HF ffc=BF at 1 -2 3.5 10 -20 30e0
  x velocity 5 else pose hold
  y force -3 gain=1 else velocity 0 else pose 10 v=1 a=2 j=3
  z distance 20 gain=4 else pose -5
  rx force 0.5 gain=2 else pose 0
  set do1=1 do8=0 do3=1
  when debounce(lowpass(F, 0.05) > 2 and avg(abs(vz) * 2 - 1, 10) < 4, 0.02) -> success
  when lowpass(Tx, 0.1) + avg(Ty, 3) / 2 != 0 -> error
