"""The exceptions of the micro-robot master (raised by the extension module too)."""

from __future__ import annotations

from typing import Any, List, Optional


class MicrorobotError(Exception):
    """Base class of every error the master reports."""


class ConfigError(MicrorobotError, ValueError):
    """The system description, an option or a parameter is unusable: unknown parameter or
    signal name, type mismatch, missing FMU, bad step or stop time, unknown method, ...

    Raised before any FMU is instantiated. The message is the one `microrobot run` prints
    (without its ``error:`` prefix)."""


class FmuError(MicrorobotError):
    """An FMU failed: a call returned fmi2Error/fmi2Fatal (or fmi2Instantiate returned NULL).

    Attributes: ``instance`` (the ssd component), ``call`` (the fmi2 function), ``time``
    (the communication point), ``status`` (2 Discard, 3 Error, 4 Fatal; None for a NULL
    instance), ``messages`` (what the FMU logged), ``result`` (a :class:`microrobot.Result`
    with the rows recorded up to the failure, or None if it failed during initialization)."""

    def __init__(self, message: str, instance: str, call: str, time: float,
                 status: Optional[int], messages: List[str], partial: Any = None):
        super().__init__(message)
        self.instance = instance
        self.call = call
        self.time = time
        self.status = status
        self.messages = list(messages)
        self._partial = partial
        self.result: Any = None

    def __reduce__(self):
        # picklable (a Dask worker sends a task's exception to the client), result included
        return (type(self), (str(self), self.instance, self.call, self.time, self.status, self.messages),
                {"result": self.result})
