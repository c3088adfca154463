"""Any arm: the robot section of a scenario, user arms in a plant, numerical IK, model-info."""
