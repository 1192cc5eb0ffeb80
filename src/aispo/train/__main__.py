"""`torchrun --nproc_per_node N -m aispo.train COMMAND ...`: the training commands with the `aispo` flags.

COMMAND is train-prior, train or train-segmenter.
"""

import sys

from ..cli import main

COMMANDS = ("train-prior", "train", "train-segmenter")

if __name__ == "__main__":
    argv = sys.argv[1:]
    if not argv or argv[0] not in COMMANDS:
        sys.exit(f"usage: python -m aispo.train {{{','.join(COMMANDS)}}} --config C --data FORMAT:PATH --out RUN ...")
    sys.exit(main(argv))
