"""Helpers for the parameter dict: turn numpy values into plain JSON for the core's parser."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from stewart.errors import ParameterError


def _plain(value: Any, key: str) -> Any:
    if isinstance(value, dict):
        return {str(k): _plain(v, f"{key}.{k}" if key else str(k)) for k, v in value.items()}
    if isinstance(value, np.ndarray):
        return _plain(value.tolist(), key)
    if isinstance(value, (list, tuple)):
        return [_plain(v, f"{key}[{i}]") for i, v in enumerate(value)]
    if isinstance(value, (bool, np.bool_)):
        raise ParameterError(f"parameter `{key}`: expected a number, got a boolean")
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        if not math.isfinite(float(value)):
            raise ParameterError(f"parameter `{key}`: {float(value)} is not finite")
        return float(value)
    if isinstance(value, str):
        return value
    raise ParameterError(f"parameter `{key}`: unsupported value of type {type(value).__name__}")


def to_json(params: dict[str, Any]) -> str:
    """The parameter dict as JSON text, numpy arrays and scalars turned into lists and floats."""
    return json.dumps(_plain(params, ""))
