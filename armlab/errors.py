"""The one exception family of the station.

Every message names the thing that failed (servo ID and joint, tag IDs, file path) and says what to do.
"""


class ArmLabError(Exception):
    """Root of every error the station reports to its user."""


class HardwareError(ArmLabError):
    """A servo, the serial adapter or the camera failed or cannot be reached."""


class CalibrationError(ArmLabError):
    """A camera calibration could not be computed or is unusable; the previous one stays in force."""


class UnreachableError(ArmLabError):
    """A target pose lies outside what the arm can reach; nothing was moved."""


class RouteBlockedError(UnreachableError):
    """Every way to a target passes something standing on the board; nothing was moved."""


class BadFileError(ArmLabError):
    """A file failed to parse or validate; it was left untouched and nothing was loaded from it."""
