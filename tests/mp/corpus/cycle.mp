start b
mp a
  when t > 0.5 -> b
  when x > 3 -> success
mp b
  when not (Fz < -2) or din2 -> a
  when t >= 2 -> error
