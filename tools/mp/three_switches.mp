# The paper's three kinds of switching (Kröger & Finkemeyer, Figs. 5-8) on
# primo's cell: the tool presses on the table and slides off its near edge
# (1: y hands over from force to pose control inside one MP), a distance
# event hands over to an MP with another task frame (2), and the tool seeing
# the table again switches to joint space (3). Units: mm, degrees, N, s.
start home

# over the table, the tool pointing down (joint space)
mp home joint
  q1 pose 0
  q2 pose 30
  q3 pose 60
  q4 pose 0
  q5 pose 90
  q6 pose 0
  when reached -> above
  when t > 10 -> error

# the task frame on the table top at x = 400 mm: y points down into the
# table, x along the base's x (toward the near edge at x = 250 mm)
mp above
  frame rf=BF at 400 0 100 -90 0 0
  x pose 0 v=60 a=300 j=3000
  y pose -3 v=60 a=300 j=3000
  z pose 0 v=60 a=300 j=3000
  when reached -> touch
  when t > 10 -> error

# 3 mm above the table, then down onto it slowly: force control once in
# contact, the pose controller (toward 20 mm below the surface) until then
mp touch
  frame rf=BF at 400 0 100 -90 0 0
  y force 10 gain=0.05 else pose 20 v=1 a=50 j=500
  when debounce(Fy > 8, 0.3) -> slide
  when t > 10 -> error

# 1. slide toward the near edge pressing with 10 N; past the edge the
#    contact ends and y's pose controller takes over (the same MP)
mp slide
  frame rf=BF at 400 0 100 -90 0 0
  x pose -170 v=40 a=300 j=3000
  y force 10 gain=0.05 else pose 20 v=20 a=200 j=2000
  when debounce(dist > 100, 0.15) -> lift
  when t > 15 -> error

# 2. a new task frame on the hand (the TCP, tool axes: z along the tool,
#    x toward the base), anchored to the world, entered when the distance
#    sensor sees the table no more: up, turning about the tool's axis
mp lift
  frame rf=HF anc=WF at 0 0 110 0 0 0
  z pose -50 v=60 a=300 j=3000
  rz pose 20 v=30 a=150 j=1500
  when reached -> back                        # up and turned: then back
  when t > 10 -> error

# back over the table (a frame on the hand again: placed where the hand is now)
mp back
  frame rf=HF anc=WF at 0 0 110 0 0 0
  x pose -100 v=60 a=300 j=1500
  when dist < 300 -> retreat
  when t > 10 -> error

# 3. the tool sees the table again: joint space, from that very cycle
mp retreat joint
  q1 pose 0
  q2 pose 30
  q3 pose 60
  q4 pose 0
  q5 pose 90
  q6 pose 0
  when reached -> success
  when t > 10 -> error
