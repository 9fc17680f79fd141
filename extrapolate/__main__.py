import os
import signal
import sys

_interrupted = []


def _on_sigint(signum, frame):
    _interrupted.append(signum)
    raise KeyboardInterrupt


def _quiet(hook):
    """`hook` (sys.excepthook's or sys.unraisablehook's), silent once
    Ctrl-C was pressed: an extension module loading then may print the
    interrupt itself (through these hooks) before it reaches us."""
    def quiet(*args):
        if not _interrupted:
            hook(*args)
    return quiet


def entry():
    """The console script `extrapolate` (also ``python3 -m extrapolate``):
    the command's exit status, Ctrl-C while the modules load included."""
    # Ctrl-C while numpy, h5py and numba load: numpy may turn the interrupt
    # into an ImportError of its C extensions, so the signal itself is noted
    hooks = sys.excepthook, sys.unraisablehook
    sys.excepthook, sys.unraisablehook = (_quiet(h) for h in hooks)
    signal.signal(signal.SIGINT, _on_sigint)
    try:
        from .files import outputs
        from .cli import main
    except (KeyboardInterrupt, ImportError):
        if not _interrupted:
            raise
        print("interrupted (Ctrl-C) before the command started; nothing was written",
              file=sys.stderr)
        sys.exit(130)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    sys.excepthook, sys.unraisablehook = hooks

    status = main()
    if outputs.hdf5_left_open:
        # a write to a full disk failed: the HDF5 library still holds that
        # (removed) file and crashes flushing it at its own shutdown; the error
        # is reported and the temporary file removed, so end here
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    sys.exit(status)


if __name__ == "__main__":
    entry()
