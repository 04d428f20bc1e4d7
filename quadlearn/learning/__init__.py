"""Learning layer: the two simulation models, the policy searches and the registry of learners."""
