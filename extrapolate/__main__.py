import os
import sys

try:
    from . import outputs
    from .cli import main
except KeyboardInterrupt:        # Ctrl-C while numpy, h5py and numba load
    print("interrupted (Ctrl-C) before the command started; nothing was written",
          file=sys.stderr)
    sys.exit(130)

status = main()
if outputs.hdf5_left_open:
    # a write to a full disk failed: the HDF5 library still holds that
    # (removed) file and crashes flushing it at its own shutdown; the error
    # is reported and the temporary file removed, so end here
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(status)
sys.exit(status)
