"""Errors users see: each names the file or field at fault and what was expected."""


class RoadevoError(Exception):
    """Base class of every error roadevo raises on bad input."""


class ConfigError(RoadevoError, ValueError):
    """A configuration file or value is wrong (unknown key, wrong type, out of range)."""


class RoadFileError(RoadevoError, ValueError):
    """A road JSON file cannot be read or does not follow the documented format."""


class TextureError(RoadevoError, ValueError):
    """A texture name is unknown or an image file cannot be read."""


class GenomeError(RoadevoError, ValueError):
    """A genome file cannot be read or does not hold 243 numbers in [0, 1]."""


class RunDirError(RoadevoError, ValueError):
    """A run directory is missing files or does not match what was asked."""


class CampaignError(RoadevoError, ValueError):
    """A campaign spec is malformed or changed under its directory, or some of its runs failed."""


class OptionalDependencyError(RoadevoError, ImportError):
    """An optional extra (for example the OpenGL baseline) is not installed or cannot start;
    the message says what to install."""


class UsageError(RoadevoError, ValueError):
    """A command-line value is malformed, missing, or contradicts another option."""


class OutputError(RoadevoError, OSError):
    """An output file (image, JSON) cannot be written where the user asked."""


class TrialsFileError(RoadevoError, ValueError):
    """A post-evaluation trials CSV (test1.csv, test2.csv) is missing or malformed."""


class RunsCsvError(RoadevoError, ValueError):
    """A table of runs (a campaign's or summarise_test1.py's runs.csv) is missing or malformed."""
