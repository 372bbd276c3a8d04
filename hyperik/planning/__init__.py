"""Planning a mission: the nodes solved in order, the path timed and checked, the plan written out."""
