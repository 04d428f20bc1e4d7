"""Simulation layer: the gait, the legs' kinematics, the MuJoCo robot and batched trials."""
