"""Implementing a design on the car: sensors, sampled controllers, margins, export.

The package holds measured sensors and estimators, sampled controllers with computation
delay, disk margins at the plant input, and export as C source and an FMU.

* :mod:`.sensors` -- the sensor vocabulary (body and wheel accelerometers, travel
  sensors) with noise;
* :mod:`.estimator` -- :func:`estimated_design`: a design's controller fed by a Kalman
  filter on those sensors;
* :mod:`.output_feedback` -- :func:`hinf_on_sensors`: H∞ output feedback on the same
  sensors (the other way to an implementable controller);
* :mod:`.sampled` -- :func:`sampled_design`: any design's controller at a sample time
  with computation delay, closed exactly on the continuous car; stability limit and
  the slowest rate within 5 % of the ideal figures; :func:`sampled_estimated_design`
  (a discrete-time Kalman filter, dlqe, at the sample rate);
* :mod:`.redesign_rates` -- :func:`slowest_redesigned_rate`: how slowly a design made in
  discrete time (a preview LQR) may run, redesigned at each rate;
* :mod:`.margins` -- :func:`disk_margins`: disk margins at the plant input, loop at a
  time and all loops at once (μ by diagonal scaling, checked against
  :func:`control.disk_margins`);
* :mod:`.export` -- :func:`export_design`: a sampled controller as dependency-free C
  (header and source) and an FMI 2.0 co-simulation FMU built by the system compiler;
* :mod:`.preview_estimated` -- :func:`estimated_preview_design`: a preview design's state
  feedback fed by a discrete Kalman filter at its rate, the previewed road a known input;
* :mod:`.structure` -- the velocity-form full car's road-warp integrator in stability
  checks;
"""

from .estimator import EstimatedDesign, RoadModel, estimated_design, estimator_model
from .export import (
    DelayedDiscreteDesign,
    c_identifier,
    delayed_discrete_design,
    discrete_controller_run,
    export_design,
    write_c,
    write_fmu,
)
from .margins import DISK_MARGIN_THRESHOLD_DB, DiskMargins, disk_margins, input_loop
from .output_feedback import hinf_on_sensors
from .preview_estimated import (
    DEFAULT_PREVIEW_ERROR,
    EstimatedPreviewDesign,
    estimated_preview_design,
)
from .rates import (
    ideal_metrics,
    rate_grid,
    sampled_metrics,
    slowest_rate_on_grid,
    slowest_rate_within,
    stability_limit,
)
from .redesign_rates import slowest_redesigned_rate
from .sampled import (
    METRICS,
    SampledDesign,
    road_table,
    sampled_design,
)
from .sampled_estimated import sampled_estimated_design
from .sensors import (
    DEFAULT_NOISE,
    SENSOR_KINDS,
    SENSOR_SETS,
    Sensor,
    noise_densities,
    sensor_set,
    sensors_of,
    with_sensor_outputs,
)

__all__ = ["EstimatedDesign", "RoadModel", "estimated_design", "DEFAULT_NOISE", "SENSOR_KINDS",
           "SENSOR_SETS", "Sensor", "noise_densities", "sensor_set", "sensors_of",
           "with_sensor_outputs", "METRICS", "SampledDesign", "ideal_metrics", "road_table",
           "sampled_design", "sampled_metrics", "slowest_rate_within", "stability_limit",
           "rate_grid", "slowest_rate_on_grid",
           "DISK_MARGIN_THRESHOLD_DB", "DiskMargins", "disk_margins", "input_loop",
           "c_identifier", "discrete_controller_run", "export_design", "write_c", "write_fmu",
           "hinf_on_sensors", "estimator_model", "sampled_estimated_design",
           "DEFAULT_PREVIEW_ERROR", "EstimatedPreviewDesign", "estimated_preview_design",
           "slowest_redesigned_rate", "DelayedDiscreteDesign", "delayed_discrete_design"]
