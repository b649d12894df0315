"""The element functions of :mod:`ispace_viz.core.scalar.elements`, made callable from numba code.

Importing this module registers every function of ``elements.ELEMENTS`` with numba
(``register_jitable``): a kernel that calls one compiles it, with ``error_model="numpy"`` and no
fastmath, as part of the kernel; Python keeps calling the function itself (the scalar twins).
Imported by the numba modules only, so ``elements`` itself never needs numba.
"""

from __future__ import annotations

from numba.extending import register_jitable

from ispace_viz.core.scalar.elements import ELEMENTS

for _element in ELEMENTS:
    register_jitable(error_model="numpy")(_element)
