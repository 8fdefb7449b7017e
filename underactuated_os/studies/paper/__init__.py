"""The paper's experiments (Sec. V) reproduced: steps, ramps, the braked launch, payloads, paths, minimum speed."""

from .experiments import EXPERIMENTS, ExperimentSetup, all_keys, reproduce, run_experiment, setup_experiment

__all__ = ["EXPERIMENTS", "ExperimentSetup", "all_keys", "reproduce", "run_experiment", "setup_experiment"]
