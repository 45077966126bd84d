mp a
  when Fq > 1 -> nowhere
