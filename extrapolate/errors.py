"""The library's errors that callers tell apart: a file that cannot serve
where it is given, a setting out of its range (named as the library
names it; the command line names its option instead), and the DEM's
run stopped by what the recorder found."""


class FileError(ValueError):
    """A file that cannot serve where it is given, with the reason."""


class RecordingError(ValueError):
    """A recording file that lacks what the extrapolation needs."""


class SettingError(ValueError):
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


class RecorderMismatch(RuntimeError):
    """The contacts found from positions are not YADE's real interactions."""


class Unstable(RuntimeError):
    """The DEM went unstable (particles left the scene, or NaN)."""
