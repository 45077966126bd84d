# Tracking a moving workpiece: the conveyor (do2 runs it) carries a block
# along the base's -x at 20 mm/s; its encoder (node 19) gives the external
# frame EF (origin: the centre of the block's top face). The task frame
# rides on EF with its motion fed forward: the tool approaches the block,
# touches it with 5 N and follows it, the force held, then leaves it.
# Units: mm, degrees, N, s.
start home

mp home joint
  q1 pose 0
  q2 pose 30
  q3 pose 60
  q4 pose 0
  q5 pose 90
  q6 pose 0
  set do2=1                              # start the conveyor
  when reached and din4 -> approach      # ... and wait until it runs at speed
  when t > 10 -> error

# 2 mm above the block's centre, riding along with it (z points down)
mp approach
  frame rf=EF anc=EF ffc=EF at 0 0 0 180 0 0
  x pose 0 v=150 a=500 j=2000
  y pose 0 v=150 a=500 j=2000
  z pose -2 v=150 a=500 j=2000
  when reached and t > 0.2 -> touch
  when din3 or t > 8 -> error            # the block reached the belt's end

# down onto it slowly; force control once in contact
mp touch
  frame rf=EF anc=EF ffc=EF at 0 0 0 180 0 0
  z force 5 gain=0.2 else pose 10 v=1 a=50 j=500
  when debounce(Fz > 4, 0.2) -> follow
  when din3 or t > 10 -> error

# follow the block, pressing with 5 N
mp follow
  frame rf=EF anc=EF ffc=EF at 0 0 0 180 0 0
  z force 5 gain=0.2 else pose 10 v=1 a=50 j=500
  when t > 3 -> leave
  when din3 -> leave
  when F > 30 -> error

# off the block and stop the conveyor
mp leave
  frame rf=EF anc=EF ffc=EF at 0 0 0 180 0 0
  z pose -50 v=60 a=300 j=3000
  set do2=0
  when reached -> success
  when t > 5 -> error
