"""Export a sampled controller as dependency-free C and as an FMI 2.0 co-simulation FMU.

:func:`write_c` writes ``<name>.h`` and ``<name>.c``: the discrete controller of a
:class:`~suspctl.implement.sampled.SampledDesign` (its computation delay among its
states), or of a design made in discrete time (a preview design, whose inputs end with
the road heights it previews) as constant matrices (``%.17g``: the doubles round-trip exactly), a state
struct and three functions::

    void <name>_reset(<name>_state *s);                        /* x = 0 */
    void <name>_output(const <name>_state *s, const double y[], double u[]);  /* u = C x + D y */
    void <name>_step(<name>_state *s, const double y[], double u[]);  /* u = C x + D y; x = A x + B y */

with the sensor and actuator names, units and the sample time in comments.  No
library but the C standard's is used (not even ``math.h``).

:func:`write_fmu` packs the same source into ``<name>.fmu``: FMI 2.0 co-simulation
(``modelDescription.xml``, ``sources/``, and ``binaries/linux64/<name>.so`` built by the
system C compiler ``cc``/``gcc`` with ``-ffp-contract=off``, so its arithmetic is the
plain double arithmetic of numpy).  Its inputs are the sensors (continuous Reals), its
outputs the forces; ``fmi2GetReal`` of an output gives ``C x + D y`` of the current
state and inputs (direct feedthrough where ``D`` is not zero) and ``fmi2DoStep`` of
exactly the sample time advances ``x = A x + B y``.  No compiler:
:class:`~suspctl.errors.CompilerNotFoundError`; a folder that cannot be written:
:class:`~suspctl.errors.ExportError`.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple
from xml.sax.saxutils import quoteattr

import control
import numpy as np

from ..errors import CompilerNotFoundError, ExportError, SampleTimeError
from ..signals import unit
from .sampled import SampledDesign
from .sensors import SENSOR_KINDS

__all__ = ["c_identifier", "write_c", "write_fmu", "export_design", "find_compiler",
           "discrete_controller_run", "DelayedDiscreteDesign", "delayed_discrete_design"]

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")


def c_identifier(name: str) -> str:
    """``name`` as a C identifier (every other character becomes ``_``).

    Parameters
    ----------
    name : str
        A design name (``lqr.quarter``).

    Returns
    -------
    str
    """
    out = re.sub(r"[^A-Za-z0-9_]", "_", str(name))
    if not out or out[0].isdigit():
        out = "c_" + out
    return out


def _is_road_channel(name: str) -> bool:
    """A preview design's road input: a previewed road or a front road at its wheel."""
    return name.startswith(("preview_road", "road"))


def _unit(name: str) -> str:
    if name.startswith("preview_"):
        name = name[len("preview_"):]
    base = name.split("_")[0]
    for kind, (u, _d) in SENSOR_KINDS.items():
        if name == kind or name.startswith(kind + "_"):
            return u
    try:
        return unit(name)
    except (KeyError, ValueError):
        return {"state": "state"}.get(base, "-")


def _role(name: str) -> str:
    """What an input is, for the FMU's description."""
    if name.startswith("preview_"):
        return "road height ahead of the wheel"
    if _is_road_channel(name):
        return "road height at the wheel"
    if any(name == k or name.startswith(k + "_") for k in SENSOR_KINDS):
        return "sensor"
    return "signal no car measures: needs an estimator"


def _ascii_unit(name: str) -> str:
    """The unit for a C comment (ASCII: ``m/s^2``)."""
    return _unit(name).replace("²", "^2").replace("·", "*")


def _matrix(name: str, M: np.ndarray) -> str:
    M = np.atleast_2d(np.asarray(M, dtype=float))
    r, c = M.shape
    if r == 0 or c == 0:
        return f"/* {name}: empty ({r}x{c}) */\n"
    rows = ",\n".join("    {" + ", ".join(f"{v:.17g}" for v in row) + "}" for row in M)
    return f"static const double {name}[{r}][{c}] = {{\n{rows}\n}};\n"


def _checked_dir(out_dir) -> Path:
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ExportError(f"cannot create the export folder {str(out)!r}: {err}") from err
    if not out.is_dir() or not os.access(out, os.W_OK):
        raise ExportError(f"the export folder {str(out)!r} is not writable; choose another "
                          "--out")
    return out


def _write_atomic(path: Path, text: str | bytes) -> None:
    data = text.encode("utf-8") if isinstance(text, str) else text
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o644)  # mkstemp's 0600 would hide the files from other users
        os.replace(tmp, path)
    except OSError as err:
        Path(tmp).unlink(missing_ok=True)
        raise ExportError(f"cannot write {str(path)!r}: {err}") from err


@dataclass(frozen=True)
class DelayedDiscreteDesign:
    """A design made in discrete time with a computation delay on its outputs, as
    :func:`export_design` exports it (:func:`delayed_discrete_design`).

    Attributes
    ----------
    design : object
        The design (its ``controller`` discrete at its sample time).
    delay : int
        Computation delay [samples].
    controller : control.StateSpace
        The design's controller with ``delay`` shift registers on its outputs.
    """

    design: object
    delay: int
    controller: control.StateSpace

    @property
    def dt(self) -> float:
        """Sample time [s]."""
        return float(self.controller.dt)

    @property
    def name(self) -> str:
        """The design's name."""
        return getattr(self.design, "name", self.controller.name)

    @property
    def plant(self):
        """The design's continuous car (for :func:`~suspctl.implement.disk_margins`)."""
        return self.design.plant

    @property
    def channels(self) -> tuple:
        """The design's inputs from outside the loop (a preview design's road)."""
        return tuple(getattr(self.design, "channels", ()))


def delayed_discrete_design(design, delay: int = 0) -> DelayedDiscreteDesign:
    """A design made in discrete time (a preview design, an estimated preview design)
    with ``delay`` samples of computation delay, for :func:`export_design`: the same
    gains, the force computed at a sample acting ``delay`` samples later.

    Parameters
    ----------
    design : object
        Its ``controller`` a discrete ``control.StateSpace`` with its sample time.
    delay : int
        Computation delay [samples], a whole number >= 0.

    Returns
    -------
    DelayedDiscreteDesign

    Raises
    ------
    TypeError
        A design whose controller is not discrete with a sample time (sample a
        continuous one with :func:`~suspctl.implement.sampled_design`).
    SampleTimeError
        A delay that is no whole number of samples >= 0, or any delay on an estimated
        preview design (its filter would not know it).
    """
    from .preview_estimated import EstimatedPreviewDesign
    from .sampled import with_output_delay

    if isinstance(design, EstimatedPreviewDesign) and delay:
        raise SampleTimeError(
            f"{design.name}: its Kalman filter predicts with the force it computes, so a "
            f"delay of {delay!r} sample(s) after it would mislead the filter; export it "
            "with --delay 0 (a filter that knows the delay is not offered)")
    ctrl = getattr(design, "controller", None)
    if not (isinstance(ctrl, control.StateSpace) and ctrl.isdtime(strict=True)
            and ctrl.dt is not True):
        raise TypeError(f"{type(design).__name__} {getattr(design, 'name', '')!r} has no "
                        "discrete controller with a sample time: sample a continuous design "
                        "with suspctl.implement.sampled_design(design, dt, delay)")
    delayed = with_output_delay(ctrl, delay)  # refuses a delay that is no whole number
    return DelayedDiscreteDesign(design, int(delay), delayed)


class _Exported(NamedTuple):
    """What the C comments and the FMU's description say of the exported controller."""

    design: str
    dt: float
    delay: int
    method: str


def _exported(sampled) -> _Exported:
    """A :class:`SampledDesign`, or a design made in discrete time (a preview design,
    an estimated preview design: its ``controller`` discrete at its sample time)."""
    if isinstance(sampled, SampledDesign):
        return _Exported(sampled.design.name, sampled.dt, sampled.delay, sampled.method)
    if isinstance(sampled, DelayedDiscreteDesign):
        return _Exported(sampled.name, sampled.dt, sampled.delay,
                         "none (designed in discrete time)")
    ctrl = getattr(sampled, "controller", None)
    if isinstance(ctrl, control.StateSpace) and ctrl.isdtime(strict=True) \
            and ctrl.dt is not True:
        return _Exported(getattr(sampled, "name", ctrl.name), float(ctrl.dt), 0,
                         "none (designed in discrete time)")
    raise TypeError(f"cannot export {type(sampled).__name__}: give a sampled design "
                    "(suspctl.implement.sampled_design(design, dt)) or a design whose "
                    "controller is discrete with its sample time")


def _c_texts(sampled, name: str) -> tuple[str, str]:
    ctrl = sampled.controller
    about = _exported(sampled)
    A, B, C, D = (np.asarray(x, dtype=float) for x in (ctrl.A, ctrl.B, ctrl.C, ctrl.D))
    n, p, m = A.shape[0], B.shape[1], C.shape[0]
    up = name.upper()
    ins = "\n".join(f" *   y[{i}]  {s}  [{_ascii_unit(s)}]"
                    + ("" if _role(s) == "sensor" else f"  ({_role(s)})")
                    for i, s in enumerate(ctrl.input_labels))
    outs = "\n".join(f" *   u[{i}]  {a}  [{_ascii_unit(a)}]"
                     for i, a in enumerate(ctrl.output_labels))
    from .. import __version__

    head = f"""/* {name}: discrete controller exported by suspctl {__version__}.
 *
 * Design: {about.design}; sample time dt = {about.dt:.17g} s
 * ({1 / about.dt:.6g} Hz); computation delay {about.delay} sample(s) (in the state);
 * controller discretised by {about.method}.
 * Every {name}_step call is one sample: read the sensors y at t_k, get the forces u
 * to apply from t_k, advance the state to t_(k+1).
 *
 * Inputs (what the controller reads; a preview design's road heights last):
{ins}
 * Outputs (actuator forces, push the body up and the wheel down):
{outs}
 *
 * x(k+1) = A x(k) + B y(k),  u(k) = C x(k) + D y(k);  SI units.  No dependencies.
 */
"""
    h = head + f"""#ifndef {up}_H
#define {up}_H

#define {up}_N_STATES {n}
#define {up}_N_INPUTS {p}
#define {up}_N_OUTPUTS {m}
#define {up}_DT {about.dt:.17g}

typedef struct {{
    double x[{max(n, 1)}];  /* state ({n} used) */
}} {name}_state;

/* y: {up}_N_INPUTS sensor values, u: {up}_N_OUTPUTS forces (orders above) */
/* x = 0 (the car at rest) */
void {name}_reset({name}_state *s);
/* u = C x + D y, the state unchanged */
void {name}_output(const {name}_state *s, const double y[], double u[]);
/* u = C x + D y, then x = A x + B y: one sample */
void {name}_step({name}_state *s, const double y[], double u[]);

#endif /* {up}_H */
"""
    body = [head, f'#include "{name}.h"\n\n', _matrix(f"{up}_A", A), _matrix(f"{up}_B", B),
            _matrix(f"{up}_C", C), _matrix(f"{up}_D", D)]
    out_lines = []
    for i in range(m):
        terms = [f"{up}_C[{i}][{j}] * s->x[{j}]" for j in range(n)]
        terms += [f"{up}_D[{i}][{j}] * y[{j}]" for j in range(p)]
        out_lines.append(f"    u[{i}] = " + (" + ".join(terms) if terms else "0.0") + ";")
    step_lines = []
    for i in range(n):
        terms = [f"{up}_A[{i}][{j}] * s->x[{j}]" for j in range(n)]
        terms += [f"{up}_B[{i}][{j}] * y[{j}]" for j in range(p)]
        step_lines.append(f"    next[{i}] = " + " + ".join(terms) + ";")
    body.append(f"""
void {name}_reset({name}_state *s)
{{
    int i;
    for (i = 0; i < {max(n, 1)}; ++i) s->x[i] = 0.0;
}}

void {name}_output(const {name}_state *s, const double y[], double u[])
{{
    (void)s; (void)y;
{chr(10).join(out_lines) if out_lines else "    (void)u;"}
}}

void {name}_step({name}_state *s, const double y[], double u[])
{{
    double next[{max(n, 1)}];
    int i;
    {name}_output(s, y, u);
{chr(10).join(step_lines)}
    for (i = 0; i < {n}; ++i) s->x[i] = next[i];
    (void)next;
}}
""")
    return h, "".join(body)


def write_c(sampled, out_dir, name: str | None = None) -> tuple[Path, Path]:
    """Write ``<name>.h`` and ``<name>.c`` of a sampled controller.

    Parameters
    ----------
    sampled : SampledDesign or a discrete design
        The sampled design (:func:`~suspctl.implement.sampled.sampled_design`), or a
        design made in discrete time (a preview design,
        :func:`~suspctl.implement.estimated_preview_design`).
    out_dir : str or Path
        Folder (created if missing).
    name : str, optional
        C identifier of the controller (default the design's name made one).

    Returns
    -------
    (Path, Path)
        The header and the source.

    Raises
    ------
    ExportError
        The folder cannot be written, or ``name`` is not a C identifier.
    """
    name = c_identifier(_exported(sampled).design) if name is None else name
    if not _IDENT.match(name):
        raise ExportError(f"name {name!r} is not a C identifier (letters, digits, _; not "
                          "starting with a digit)")
    out = _checked_dir(out_dir)
    h, c = _c_texts(sampled, name)
    _write_atomic(out / f"{name}.h", h)
    _write_atomic(out / f"{name}.c", c)
    return out / f"{name}.h", out / f"{name}.c"


def find_compiler() -> str:
    """The system C compiler (``$CC``, ``cc`` or ``gcc`` on the PATH).

    Returns
    -------
    str
        Its path.

    Raises
    ------
    CompilerNotFoundError
        None found.
    """
    for cand in (os.environ.get("CC"), "cc", "gcc"):
        if cand and shutil.which(cand):
            return shutil.which(cand)
    raise CompilerNotFoundError(
        "no C compiler found ($CC, cc or gcc on the PATH): the FMU's binary cannot be "
        "built; install one (Debian: apt-get install gcc) or export the C files alone")


_FMI_WRAPPER = r"""/* FMI 2.0 co-simulation wrapper of @NAME@ (generated by suspctl). */
#include <stdlib.h>
#include <string.h>
#include "@NAME@.h"

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef enum { fmi2DoStepStatus, fmi2PendingStatus, fmi2LastSuccessfulTime,
               fmi2Terminated } fmi2StatusKind;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status,
                                   fmi2String, fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#define EXPORT __attribute__((visibility("default")))
#define NY @NY@
#define NU @NU@

typedef struct {
    @NAME@_state s;
    double y[NY > 0 ? NY : 1];
    double u[NU > 0 ? NU : 1];
    double time;
    fmi2CallbackFunctions cb;
    char *instance;
} Instance;

static void logmsg(Instance *c, fmi2Status st, const char *msg)
{
    if (c && c->cb.logger) c->cb.logger(c->cb.componentEnvironment, c->instance, st, "error", msg);
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                                      const fmi2String cat[]) { (void)c; (void)on; (void)n; (void)cat; return fmi2OK; }

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                     fmi2String location, const fmi2CallbackFunctions *cb,
                                     fmi2Boolean visible, fmi2Boolean logging)
{
    Instance *c;
    (void)location; (void)visible; (void)logging;
    if (type != fmi2CoSimulation || !guid || strcmp(guid, "@GUID@") != 0) return NULL;
    c = (Instance *)calloc(1, sizeof(Instance));
    if (!c) return NULL;
    if (cb) c->cb = *cb;
    c->instance = (char *)calloc(strlen(name ? name : "") + 1, 1);
    if (c->instance && name) strcpy(c->instance, name);
    @NAME@_reset(&c->s);
    return c;
}

EXPORT void fmi2FreeInstance(fmi2Component c)
{
    Instance *i = (Instance *)c;
    if (!i) return;
    free(i->instance);
    free(i);
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDefined, fmi2Real tol,
                                      fmi2Real start, fmi2Boolean stopDefined, fmi2Real stop)
{
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    ((Instance *)c)->time = start;
    return fmi2OK;
}
EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
EXPORT fmi2Status fmi2Reset(fmi2Component c)
{
    Instance *i = (Instance *)c;
    @NAME@_reset(&i->s);
    memset(i->y, 0, sizeof(i->y));
    i->time = 0.0;
    return fmi2OK;
}

/* value references: 0 .. NY-1 the sensors (inputs), NY .. NY+NU-1 the forces (outputs) */
EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                              fmi2Real value[])
{
    Instance *i = (Instance *)c;
    size_t k;
    @NAME@_output(&i->s, i->y, i->u);
    for (k = 0; k < n; ++k) {
        if (vr[k] < NY) value[k] = i->y[vr[k]];
        else if (vr[k] < NY + NU) value[k] = i->u[vr[k] - NY];
        else { logmsg(i, fmi2Error, "unknown value reference"); return fmi2Error; }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                              const fmi2Real value[])
{
    Instance *i = (Instance *)c;
    size_t k;
    for (k = 0; k < n; ++k) {
        if (vr[k] < NY) i->y[vr[k]] = value[k];
        else { logmsg(i, fmi2Error, "only the sensor inputs can be set"); return fmi2Error; }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noPrior)
{
    Instance *i = (Instance *)c;
    double rel = (h - @NAME_UP@_DT) / @NAME_UP@_DT;
    (void)noPrior;
    if (rel > 1e-9 || rel < -1e-9) {
        logmsg(i, fmi2Error, "the communication step must equal the controller's sample time");
        return fmi2Error;
    }
    @NAME@_step(&i->s, i->y, i->u);
    i->time = t + h;
    return fmi2OK;
}

#define UNSUPPORTED { (void)c; return fmi2Error; }
EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) { (void)vr; (void)v; (void)c; return n ? fmi2Error : fmi2OK; }
EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) { (void)vr; (void)v; (void)c; return n ? fmi2Error : fmi2OK; }
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) { (void)vr; (void)v; (void)c; return n ? fmi2Error : fmi2OK; }
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) { (void)vr; (void)v; (void)c; return n ? fmi2Error : fmi2OK; }
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) { (void)vr; (void)v; (void)c; return n ? fmi2Error : fmi2OK; }
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) { (void)vr; (void)v; (void)c; return n ? fmi2Error : fmi2OK; }
EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; UNSUPPORTED }
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)s; UNSUPPORTED }
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)s; UNSUPPORTED }
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) { (void)s; (void)n; UNSUPPORTED }
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) { (void)s; (void)b; (void)n; UNSUPPORTED }
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s) { (void)s; (void)b; (void)n; UNSUPPORTED }
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference a[], size_t na, const fmi2ValueReference b[], size_t nb, const fmi2Real dv[], fmi2Real r[]) { (void)a; (void)na; (void)b; (void)nb; (void)dv; (void)r; UNSUPPORTED }
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], const fmi2Real v[]) { (void)vr; (void)n; (void)o; (void)v; UNSUPPORTED }
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer o[], fmi2Real v[]) { (void)vr; (void)n; (void)o; (void)v; UNSUPPORTED }
EXPORT fmi2Status fmi2CancelStep(fmi2Component c) UNSUPPORTED
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v) { (void)k; (void)v; UNSUPPORTED }
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v)
{
    if (k == fmi2LastSuccessfulTime) { *v = ((Instance *)c)->time; return fmi2OK; }
    return fmi2Error;
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v) { (void)k; (void)v; UNSUPPORTED }
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v) { (void)k; (void)v; UNSUPPORTED }
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v) { (void)k; (void)v; UNSUPPORTED }
"""


def _model_description(sampled, name: str, guid: str) -> str:
    ctrl = sampled.controller
    about = _exported(sampled)
    D = np.asarray(ctrl.D)
    vars_, idx = [], 1
    for s in ctrl.input_labels:
        vars_.append(f'    <ScalarVariable name={quoteattr(s)} valueReference="{idx - 1}" '
                     f'causality="input" variability="continuous" description='
                     f'{quoteattr(_role(s) + " [" + _unit(s) + "]")}>\n'
                     f'      <Real start="0.0" unit={quoteattr(_unit(s))}/>\n'
                     '    </ScalarVariable>')
        idx += 1
    outs = []
    units = sorted({_unit(s) for s in list(ctrl.input_labels) + list(ctrl.output_labels)})
    for j, a in enumerate(ctrl.output_labels):
        vars_.append(f'    <ScalarVariable name={quoteattr(a)} valueReference="{idx - 1}" '
                     f'causality="output" variability="discrete" initial="calculated" '
                     f'description={quoteattr("actuator force [" + _unit(a) + "]")}>\n'
                     f'      <Real unit={quoteattr(_unit(a))}/>\n'
                     '    </ScalarVariable>')
        deps = " ".join(str(k + 1) for k in range(D.shape[1]) if D[j, k] != 0)
        outs.append((idx, deps))
        idx += 1
    unit_defs = "\n".join(f"    <Unit name={quoteattr(u)}/>" for u in units)
    out_xml = "\n".join(f'      <Unknown index="{i}" dependencies="{d}"/>' for i, d in outs)
    return f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName={quoteattr(name)} guid="{guid}"
  description={quoteattr(f"suspctl controller {about.design}, dt = {about.dt:g} s, delay {about.delay} sample(s)")}
  generationTool="suspctl" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier={quoteattr(name)} canHandleVariableCommunicationStepSize="false"
    canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true"/>
  <UnitDefinitions>
{unit_defs}
  </UnitDefinitions>
  <DefaultExperiment startTime="0.0" stepSize="{about.dt:.17g}"/>
  <ModelVariables>
{chr(10).join(vars_)}
  </ModelVariables>
  <ModelStructure>
    <Outputs>
{out_xml}
    </Outputs>
    <InitialUnknowns>
{out_xml}
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
"""


def write_fmu(sampled, out_dir, name: str | None = None, compiler: str | None = None) -> Path:
    """Build ``<name>.fmu`` (FMI 2.0 co-simulation, linux64 binary and sources).

    Parameters
    ----------
    sampled : SampledDesign or a discrete design
        The sampled design, or a design made in discrete time (a preview design,
        :func:`~suspctl.implement.estimated_preview_design`).
    out_dir : str or Path
        Folder (created if missing).
    name : str, optional
        Model identifier, a C identifier (default the design's name made one).
    compiler : str, optional
        C compiler (default :func:`find_compiler`).

    Returns
    -------
    Path
        The FMU.

    Raises
    ------
    CompilerNotFoundError
        No C compiler.
    ExportError
        The folder cannot be written, or the compiler fails (its message quoted).
    """
    name = c_identifier(_exported(sampled).design) if name is None else name
    if not _IDENT.match(name):
        raise ExportError(f"name {name!r} is not a C identifier")
    out = _checked_dir(out_dir)
    cc = compiler or find_compiler()
    h, c = _c_texts(sampled, name)
    ctrl = sampled.controller
    guid = "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, f"suspctl:{name}:{c}")) + "}"
    wrapper = (_FMI_WRAPPER.replace("@NAME_UP@", name.upper()).replace("@NAME@", name)
               .replace("@NY@", str(ctrl.ninputs)).replace("@NU@", str(ctrl.noutputs))
               .replace("@GUID@", guid))
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        (tmp / "sources").mkdir()
        (tmp / "binaries" / "linux64").mkdir(parents=True)
        (tmp / "sources" / f"{name}.h").write_text(h, encoding="utf-8")
        (tmp / "sources" / f"{name}.c").write_text(c, encoding="utf-8")
        (tmp / "sources" / "fmi2_wrapper.c").write_text(wrapper, encoding="utf-8")
        (tmp / "modelDescription.xml").write_text(_model_description(sampled, name, guid),
                                                  encoding="utf-8")
        so = tmp / "binaries" / "linux64" / f"{name}.so"
        cmd = [cc, "-shared", "-fPIC", "-O2", "-ffp-contract=off", "-std=c99",
               "-o", str(so), str(tmp / "sources" / "fmi2_wrapper.c"),
               str(tmp / "sources" / f"{name}.c"), "-I", str(tmp / "sources")]
        run = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if run.returncode != 0:
            raise ExportError(f"the C compiler {cc} failed on {name}: {run.stderr[-2000:]}")
        fmu = out / f"{name}.fmu"
        part = out / f".{name}.fmu.part"
        try:
            with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
                for f in sorted(tmp.rglob("*")):
                    if f.is_file():
                        z.write(f, f.relative_to(tmp).as_posix())
            os.replace(part, fmu)
        except OSError as err:
            part.unlink(missing_ok=True)
            raise ExportError(f"cannot write {str(fmu)!r}: {err}") from err
    return fmu


def export_design(sampled, out_dir, name: str | None = None, fmu: bool = True) -> dict:
    """Write the C files and (unless ``fmu=False``) the FMU of a sampled design.

    Parameters
    ----------
    sampled : SampledDesign or a discrete design
        The sampled design, or a design made in discrete time (a preview design,
        :func:`~suspctl.implement.estimated_preview_design`).
    out_dir : str or Path
        Folder.
    name : str, optional
        C identifier (default the design's name made one).
    fmu : bool
        Build the FMU too.

    Returns
    -------
    dict
        ``{"h": Path, "c": Path, "fmu": Path or None, "inputs": [(name, unit)],
        "outputs": [(name, unit)]}``.
    """
    hp, cp = write_c(sampled, out_dir, name)
    fp = write_fmu(sampled, out_dir, name) if fmu else None
    ctrl = sampled.controller
    return {"h": hp, "c": cp, "fmu": fp,
            "inputs": [(s, _unit(s)) for s in ctrl.input_labels],
            "outputs": [(a, _unit(a)) for a in ctrl.output_labels]}


def discrete_controller_run(sampled, y: np.ndarray) -> np.ndarray:
    """suspctl's own run of the discrete controller on a sensor trace (the reference
    the exported C and FMU are checked against).

    Parameters
    ----------
    sampled : SampledDesign or a discrete design
        The sampled design, or a design made in discrete time (a preview design,
        :func:`~suspctl.implement.estimated_preview_design`).
    y : ndarray, shape (n_sensors, T)
        Sensor samples, one column per sample [SI units].

    Returns
    -------
    ndarray, shape (n_forces, T)
        ``u(k) = C x(k) + D y(k)``, ``x(k+1) = A x(k) + B y(k)``, ``x(0) = 0`` [N].
    """
    ctrl = sampled.controller
    A, B, C, D = (np.asarray(x, dtype=float) for x in (ctrl.A, ctrl.B, ctrl.C, ctrl.D))
    y = np.atleast_2d(np.asarray(y, dtype=float))
    x = np.zeros(A.shape[0])
    u = np.empty((C.shape[0], y.shape[1]))
    for k in range(y.shape[1]):
        u[:, k] = C @ x + D @ y[:, k]
        x = A @ x + B @ y[:, k]
    return u
