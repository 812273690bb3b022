"""The planner: actions on objects (paper, stage 3): states, machines, planning, learning."""
