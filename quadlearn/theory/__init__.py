"""Theory layer: finite MDPs and POMDPs for chapters 2 and 3, in plain numpy (no MuJoCo)."""
