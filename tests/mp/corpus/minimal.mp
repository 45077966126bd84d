mp a
  when t > 1 -> success
