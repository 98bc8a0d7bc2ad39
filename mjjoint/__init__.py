"""mjjoint: Eddy's (1977) nonlinear C7–T1 joint in MuJoCo, cross-checked by an independent reference.

Importing it registers the MuJoCo engine plugin ``mjjoint.tissue`` (:mod:`mjjoint.native`), so that
the scenes it writes run with their tissue forces in any MuJoCo of this process.
"""

from mjjoint.native import register_plugin as _register_plugin

__version__ = "0.1.0"

_register_plugin()
