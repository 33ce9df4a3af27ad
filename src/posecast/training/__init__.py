"""Training: the trainer, losses, schedules, early stopping, checkpoints, DDP, and the experiment wiring."""

from posecast.lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(
    __name__,
    {
        "posecast.training.checkpoint": (
            "capture_rng_state",
            "restore_rng_state",
        ),
        "posecast.training.config": (
            "DataConfig",
            "EvalConfig",
            "ExperimentConfig",
            "TrainConfig",
        ),
        "posecast.training.early_stopping": ("EarlyStopping",),
        "posecast.training.experiment": (
            "build_trainer",
            "kept_rng_state",
            "seed_everything",
            "train_experiment",
        ),
        "posecast.training.losses": (
            "LOSSES",
            "euler_loss",
            "joint_wise_loss",
            "mse_loss",
        ),
        "posecast.training.schedules": (
            "learning_rate",
            "per_epoch",
            "staircase",
        ),
        "posecast.training.trainer": (
            "FitResult",
            "Trainer",
            "TrainingDiverged",
        ),
    },
)
