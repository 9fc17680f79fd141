"""The library's errors that callers tell apart, one tree under
:class:`Error`: a file that cannot serve where it is given (any file, a
recording, a bed, an output that would destroy an input or did not fit), a
scene or a setting out of its range (named as the library names it; the
command line names its option instead), files without their timings, and
the DEM's run stopped by what the recorder found.  Each is also the
built-in class callers caught before (ValueError, RuntimeError)."""
import functools


class Error(Exception):
    """Any error of this library that a caller may tell apart."""


class FileError(Error, ValueError):
    """A file that cannot serve where it is given, with the reason."""


class RecordingError(Error, ValueError):
    """A recording file that lacks what the extrapolation needs."""


class BedMismatch(Error, ValueError):
    """The bed file was made by another scene (another key)."""


class OutputError(Error, ValueError):
    """An output that would destroy an input, with both names."""


class DiskFull(OutputError):
    """An output that did not fit on its disk (its temporary file removed)."""


class NoTiming(Error, ValueError):
    """Files without the measured seconds (the data contract makes them optional)."""


class SceneError(Error, ValueError):
    """A scene that cannot be run, with the reason."""


class SettingError(Error, ValueError):
    """A setting that cannot be used: `setting` is its name (as in
    :class:`~extrapolate.method.extrapolation.Settings`), `text` the
    reason, where ``{setting}`` stands for the name."""

    def __init__(self, setting, text):
        self.setting, self.text = setting, text
        super().__init__(self.naming(setting))

    def __reduce__(self):          # as raised in a pool's process, to its parent
        return type(self), (self.setting, self.text)

    def naming(self, name):
        """The message with the setting called `name`."""
        return self.text.replace("{setting}", name)


class Refused(Error, ValueError, SystemExit):
    """A mistake refused when the library's object is made (a Recorder, a
    HeatedWall, the heat engines), before any DEM step.  A ValueError to a
    script that catches it; uncaught, it ends the script as SystemExit
    does, which YADE's ``yade -x`` passes on: its one line on stderr
    ("refused: WHY", status 1), not a traceback."""

    def __init__(self, message):
        super().__init__(message)
        self.code = f"refused: {message}"


def refusing(make):
    """`make` (a constructor or function of the library), whose ValueError
    or TypeError for its inputs is raised as :class:`Refused`."""
    @functools.wraps(make)
    def made(*args, **kwargs):
        try:
            return make(*args, **kwargs)
        except Refused:
            raise
        except (ValueError, TypeError) as e:
            raise Refused(str(e)) from e
    return made


class RecorderMismatch(Error, RuntimeError):
    """The contacts found from positions are not YADE's real interactions."""


class PaceTooCoarse(Error, RuntimeError):
    """The contacts sampled at the recorder's pace do not conduct what YADE's
    heat engine did over the first recorded period."""


class Unstable(Error, RuntimeError):
    """The DEM went unstable (particles left the scene, or NaN)."""


class Stopped(Error, SystemExit):
    """A recording that did not complete, as one line (`str`), with the
    exit status a script ends with (`status`: 1 a run stopped, 2 refused
    or a full disk) and `hard`: the process must end by os._exit (HDF5
    still holds a file whose writes failed, and crashes freeing it).  The
    recorder prints the line where the run stops; uncaught, the exception
    ends the script with its status as SystemExit does (YADE's ``yade -x``
    passes it on): the library itself ends no process."""

    def __init__(self, line, status, hard=False):
        super().__init__(line)
        self.code = status
        self.status, self.hard = status, hard
