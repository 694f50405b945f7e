"""The robot's view of the world: simulated sensors, the state estimator and the true wind
estimated from the apparent wind. Between the plant and the guidance in the loop
(:func:`sailnmpc.sim.loop.simulate`) when a scenario has a ``[sensors]`` table."""
