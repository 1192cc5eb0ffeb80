"""`torchrun --nproc_per_node N -m aispo.train {train-prior,train} ...`: the same flags as the `aispo` commands."""

import sys

from ..cli import main

if __name__ == "__main__":
    argv = sys.argv[1:]
    if not argv or argv[0] not in ("train-prior", "train"):
        sys.exit("usage: python -m aispo.train {train-prior,train} --config C --data FORMAT:PATH --out RUN ...")
    sys.exit(main(argv))
