"""Training: the trainer, losses, schedules, early stopping, checkpoints, DDP, and the experiment wiring."""

from posecast.training.checkpoint import capture_rng_state, restore_rng_state
from posecast.training.config import DataConfig, EvalConfig, ExperimentConfig, TrainConfig
from posecast.training.early_stopping import EarlyStopping
from posecast.training.experiment import build_trainer, seed_everything, train_experiment
from posecast.training.losses import LOSSES, euler_loss, joint_wise_loss, mse_loss
from posecast.training.schedules import learning_rate, per_epoch, staircase
from posecast.training.trainer import FitResult, Trainer, TrainingDiverged

__all__ = [
    "DataConfig",
    "TrainConfig",
    "EvalConfig",
    "ExperimentConfig",
    "Trainer",
    "TrainingDiverged",
    "FitResult",
    "EarlyStopping",
    "train_experiment",
    "build_trainer",
    "seed_everything",
    "capture_rng_state",
    "restore_rng_state",
    "learning_rate",
    "staircase",
    "per_epoch",
    "LOSSES",
    "joint_wise_loss",
    "mse_loss",
    "euler_loss",
]
