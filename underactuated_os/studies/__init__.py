"""Studies built on the package: the paper's experiments, robustness campaigns, operation counts, speed."""
