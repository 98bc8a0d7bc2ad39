"""mjjoint: Eddy's (1977) nonlinear C7–T1 joint in MuJoCo, cross-checked by an independent reference.

Importing it registers the MuJoCo engine plugin ``mjjoint.tissue`` (:mod:`mjjoint.native`), so that
the scenes it writes run with their tissue forces in any MuJoCo of this process. Where its compiled
library cannot be loaded or built for the installed MuJoCo, the import still succeeds and prints one
line on stderr: what is wrong and the command that fixes it (``mjjoint doctor`` shows the details).
"""

import sys as _sys

from mjjoint.native import register_plugin as _register_plugin

__version__ = "0.1.0"

if (_reason := _register_plugin()) is not None:
    print(f"mjjoint: {_reason}", file=_sys.stderr)
