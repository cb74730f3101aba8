"""The error hierarchy of sag. Everything we raise on purpose derives from :class:`SagError`."""


class SagError(Exception):
    """Root of all sag errors; ``exit_code`` is what the ``sag`` command exits with."""

    exit_code = 2


class ConfigError(SagError):
    """Bad user input: a scenario file, a CLI override, a tree XML. The message says where."""


class ModelError(SagError):
    """A model file is missing something the code needs (a joint, site, body or actuator name)."""


class SimulationError(SagError):
    """The simulation thread failed; the original exception is chained."""

    exit_code = 3


class RecordMismatchError(SagError):
    """A run's record does not match its own fingerprints: the record or an input file changed."""

    exit_code = 1
