"""Connected free regions of a map: the one labelling that map generation, the training maps and
pair drawing share.

scipy is imported on the first call, not with this module, so that ``import qnav.world`` (and
every ``qnav`` command that only reads maps) starts without it.
"""

from __future__ import annotations

import numpy as np


def free_regions(free: np.ndarray, corner_cutting: bool = False) -> tuple[np.ndarray, int]:
    """Label the connected regions of ``free`` (H, W) bool, ``True`` free: ``(labels, n)``, with
    ``labels`` (H, W) int, 0 on blocked cells and 1..n on free ones.

    Without corner cutting two free cells are joined by a legal 8-connected path exactly when
    they are joined by a 4-connected one (each legal diagonal has a free side), so 4-connectivity
    is used; with corner cutting, 8-connectivity.
    """
    from scipy import ndimage

    structure = ndimage.generate_binary_structure(2, 2 if corner_cutting else 1)
    labels, n = ndimage.label(free, structure=structure)
    return labels, int(n)
