"""Exceptions raised by suspctl, each naming the cause and what would fix it."""

from __future__ import annotations

__all__ = [
    "UnknownNameError",
    "UnstableSystemError",
    "SpecNotMetError",
    "InfeasibleDesignError",
    "SolverError",
    "NormMismatchError",
    "MissingDependencyError",
    "CarFileError",
    "SimulationDivergedError",
    "InvalidRangeError",
    "SchedulerUnreachableError",
    "OutsideScheduleError",
    "UnobservableError",
    "InvalidNoiseError",
    "SampleTimeError",
    "ExportError",
    "CompilerNotFoundError",
    "IncompatibleModelError",
    "InvalidStudyIdError",
    "ReportWriteError",
    "ResultsFileError",
    "SkippedFileWarning",
    "TooLargeError",
    "CoarseSamplingWarning",
    "InvalidAddressError",
    "InvalidArgumentError",
    "VehicleRangeWarning",
    "LiftOffAtRestError",
]


class UnknownNameError(KeyError, ValueError):
    """A name (preset, signal, study, field) that does not exist; lists valid ones."""

    def __str__(self) -> str:  # KeyError would quote the whole message
        return str(self.args[0]) if self.args else ""


def unknown(kind: str, name, valid) -> UnknownNameError:
    """An :class:`UnknownNameError` for ``name`` listing the ``valid`` choices.

    Parameters
    ----------
    kind : str
        What was looked up (``"preset"``, ``"output"`` ...), for the message.
    name : object
        The name that does not exist.
    valid : iterable
        The names that do; the closest of them (:func:`difflib.get_close_matches`)
        end the message.
    """
    import difflib

    valid = list(valid)
    close = difflib.get_close_matches(str(name), [str(v) for v in valid], n=3, cutoff=0.6)
    hint = f" (closest: {', '.join(map(repr, close))})" if close else ""
    return UnknownNameError(f"unknown {kind} {name!r}; valid: {', '.join(map(str, valid))}"
                            + hint)


class UnstableSystemError(ValueError):
    """A closed loop (or plant) that must be stable is not."""


class SpecNotMetError(ValueError):
    """No design meets a required specification; names the spec and the best value."""


class InfeasibleDesignError(ValueError):
    """An optimisation problem (LMI, constrained tuning) has no feasible point."""


class SolverError(RuntimeError):
    """A numerical solver did not return a trustworthy solution."""


class NormMismatchError(RuntimeError):
    """An independently computed norm disagrees with the one a design claims."""


class MissingDependencyError(ImportError):
    """An optional package is needed; the message says which extra installs it."""


class CarFileError(ValueError):
    """A TOML car file that does not describe a valid car; names the file and the key."""


class SimulationDivergedError(SolverError):
    """A time simulation grew without bound; the message names the time and signal."""


class InvalidRangeError(ValueError):
    """An uncertainty range that cannot describe a physical car (a bound outside the
    field's rule, lower > upper, a relative range crossing zero, no samples)."""


class SchedulerUnreachableError(ConnectionError):
    """A Dask scheduler address that did not answer within the stated timeout."""


class OutsideScheduleError(ValueError):
    """A plant or a value of the scheduling quantity that a gain-scheduled design does
    not cover (outside its certified range, or a plant off its family)."""


class UnobservableError(ValueError):
    """A sensor set from which the states a controller needs cannot be estimated; names
    the unobservable mode (its eigenvalue and the states it moves)."""


class InvalidNoiseError(ValueError):
    """A sensor noise density (or road-noise intensity) that is negative, zero or not
    finite; names the sensor."""


class SampleTimeError(ValueError):
    """A sample time (or computation delay) at or beyond the sampled loop's stability
    limit, or not a finite positive number; names the limit."""


class ExportError(OSError):
    """An export target that cannot be written (folder not writable, a name that is not
    a C identifier); names the path."""


class CompilerNotFoundError(MissingDependencyError):
    """No C compiler to build an FMU's binary with; says which one was looked for."""


class IncompatibleModelError(ValueError):
    """A design family that cannot work on this car or plant form as asked (e.g. a
    spring on the absolute heave of a velocity-input plant, which has no absolute
    positions); the message names the reason and the fix (another form, a washout,
    another family)."""


class InvalidStudyIdError(ValueError):
    """A study id that is not a plain folder name (see
    :data:`suspctl.report.store.STUDY_ID_PATTERN`): it would write outside ``--out``."""


class ReportWriteError(OSError):
    """A report (or its output folder) that could not be written: names the path, the
    cause (a full disk, no permission, a file in the way) and says the previous report
    is intact."""


class ResultsFileError(ValueError):
    """A ``results.json`` that cannot be read (truncated, not JSON, missing keys); names
    the file."""


class SkippedFileWarning(UserWarning):
    """A file skipped so the others go on (a broken design script, a corrupt
    ``results.json``); the message names the file and why."""


class TooLargeError(MemoryError):
    """Work whose memory (or time) estimate cannot fit, refused before it starts; the
    message gives the estimate and the way out (``reduce=``, ``outputs=``, chunking, a
    Dask scheduler)."""


class CoarseSamplingWarning(UserWarning):
    """A road feature spanning too few time samples for its figures to be trusted; the
    message says how many and the step that would do."""


class InvalidAddressError(ValueError):
    """A Dask scheduler address that is not one (``tcp://host:port``, ``tls://...`` or
    ``local``), refused before any connection is tried."""


class InvalidArgumentError(TypeError, ValueError):
    """An argument of the wrong kind (a string or a list where a dict of numbers is
    expected, ...); names the argument and what it accepts."""


class VehicleRangeWarning(UserWarning):
    """A parameter or a mode outside the range of road vehicles (likely a unit slip:
    springs in kN/m, lengths in mm); names the field, the range and the likely unit.
    The ranges are :data:`suspctl.params.VEHICLE_RANGES` and
    :data:`suspctl.params.MODE_RANGES_HZ`.  A warning, not an error: a test rig or a
    scale model may lie outside them (silence it with :mod:`warnings` filters)."""


class LiftOffAtRestError(ValueError):
    """A car whose static equilibrium leaves a tyre with no load (a wheel off the
    ground at rest), so no linear model about that rest position is the car; names the
    corner, its load and what would put the wheel back on the road."""
