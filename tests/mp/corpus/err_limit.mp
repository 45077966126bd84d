mp bad
  x pose 1 v=0
