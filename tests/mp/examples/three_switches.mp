# The paper's three kinds of switching (Kröger & Finkemeyer, Figs. 5-8) as
# one MP net. Units: mm, degrees, N, N m, s.

start approach

# 1. Approach the table in task space; when the tool touches it, y (here the
#    axis towards the surface) hands over from pose to force control; when
#    contact ends, the pose controller takes y back (the same MP).
mp approach
  frame rf=BF anc=BF ffc=none at 400 0 300 180 0 0
  x   pose 50 v=100 a=500 j=5000
  y   force 10 gain=2 else pose 40 v=50 a=200 j=2000
  z   pose hold
  when lowpass(Fy, 0.02) > 8 and t > 0.5 -> slide
  when t > 8 -> error

# 2. A new task frame, anchored to the hand, entered on a sensor event: the
#    distance sensor sees the edge of the workpiece.
mp slide
  frame rf=HF anc=WF at 0 0 120 0 0 90
  x   pose 100 v=80 a=400 j=4000
  z   distance 15 gain=5 else pose 0
  set do1=1
  when debounce(dist > 60, 0.01) -> retreat   # the edge: the surface is gone
  when din1 or abs(Fz) > 40 -> error
  when t > 6 -> error

# 3. Task space to joint space, instantaneously, on the same sensor event.
mp retreat joint
  q2 pose -10 v=60 a=300 j=3000
  q3 pose 80
  set do1=0
  when reached -> success
  when t > 10 -> error
