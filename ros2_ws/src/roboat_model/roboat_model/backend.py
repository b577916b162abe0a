"""The few array operations the model needs, for numpy and for CasADi.

The dynamics are written once (``roboat_model.vessel``) against this interface, so the plant's
numpy model and the NMPC's CasADi model are the same code, not two transcriptions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence

import numpy as np


@dataclass(frozen=True)
class Backend:
    name: str
    sin: Callable[[Any], Any]
    cos: Callable[[Any], Any]
    stack: Callable[[Sequence[Any]], Any]


NUMPY = Backend("numpy", np.sin, np.cos, lambda items: np.array(items, dtype=float))


def casadi_backend() -> Backend:
    import casadi as ca  # imported lazily: only the NMPC needs CasADi

    return Backend("casadi", ca.sin, ca.cos, lambda items: ca.vertcat(*items))
