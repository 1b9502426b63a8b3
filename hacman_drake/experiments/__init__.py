"""Experiment grids (methods x variants x seeds at a step budget) run as Ray Tune trials, and the
paper's tables (5: baselines, 6: ablations, 2: generalisation) made from their results."""
