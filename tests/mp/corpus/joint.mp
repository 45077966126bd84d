mp home joint
  q1 pose 0 v=30
  q2 velocity -5 else pose hold
  q6 pose 90 a=100 j=1000
  when reached and debounce(abs(q1) < 0.1, 0.01) -> success
  when t > 5 or din8 -> error
