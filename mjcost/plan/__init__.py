"""Planning: scenarios, CHOMP, the planning problem, executed timing, plan verdicts and plan files."""
