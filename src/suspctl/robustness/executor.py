"""Where chunks of samples run: this old path is :mod:`suspctl.executor` itself.

The executor moved to the package's lowest layer (:mod:`suspctl.executor`), because
:mod:`suspctl.uncertain` runs its sampling through it and importing it from here ran
``suspctl/robustness/__init__.py`` (a loop back to :mod:`suspctl.uncertain`). Importing
``suspctl.robustness.executor`` still works and gives the same module object, so
settings and patches made through either name are one.
"""

import sys

from .. import executor as _executor

sys.modules[__name__] = _executor
