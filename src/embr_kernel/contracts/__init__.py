"""What plugins implement and the engine drives: segments and actuators, blend policies,
autonomous behaviours, front-ends and speech planners.

Layer 2 of 7: imports ``core`` only."""
