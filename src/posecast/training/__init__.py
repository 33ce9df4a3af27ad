"""Training: the trainer, losses, schedules, early stopping, checkpoints."""
