# Tracking a workpiece on the conveyor: the task frame rides on the external
# frame EF (the conveyor's encoder node), the feed-forward comes from it, the
# tool approaches, touches with 5 N and follows. Units: mm, degrees, N, s.

mp approach
  frame rf=EF anc=EF ffc=EF at 0 0 50 180 0 0
  x   pose 0
  y   pose 0
  z   force 5 gain=1.5 else pose -20 v=40 a=200 j=2000
  when avg(Fz, 20) >= 4.5 -> follow
  when t > 5 -> error

mp follow
  frame rf=EF ffc=EF at 0 0 50 180 0 0
  z   force 5 gain=1.5 else pose -20
  when t > 3 and abs(avg(Fz, 20) - 5) < 0.5 -> success
  when F > 30 or not (dist < 200) -> error
  when t > 10 -> error
