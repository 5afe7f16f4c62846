"""Controllers: baselines, classical MRAC and L1, and the augmentation of a black-box baseline."""
