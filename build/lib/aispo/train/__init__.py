"""Two-stage training: `aispo train-prior` (stage 1) and `aispo train` (stage 2); `torchrun -m aispo.train`."""

from .engine import Trainer, TrainingError, TrainOptions

__all__ = ["Trainer", "TrainOptions", "TrainingError"]
