mp a
  when ((((((t)))))) > -(-(1)) and 1 + 2 * 3 - 4 / 5 >= abs(-7) -> success
