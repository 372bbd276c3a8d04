"""Planning a mission: the nodes solved in order, the path timed and checked between them, the plan written
to its folder."""
