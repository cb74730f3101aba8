"""Tasks: what drives the robot in a scenario and what counts as success."""
