"""A plotly figure as the dict plotly.js reads, made without deep-copying the figure.

:meth:`plotly.graph_objects.Figure.to_dict` deep-copies every property of a figure (its whole
template too) only to turn numeric arrays into typed-array specs in place; with a few dozen
figures per report that copy was a good part of the rendering time. :func:`figure_dict` makes
the same dict (:func:`typed_arrays` applies plotly's rule into new containers) and leaves the
figure untouched.
"""

from __future__ import annotations

from typing import Any

from _plotly_utils.utils import is_homogeneous_array, is_skipped_key, to_typed_array_spec
from plotly.basedatatypes import BaseFigure
from plotly.io._utils import validate_coerce_fig_to_dict


def figure_dict(fig: Any) -> dict[str, Any]:
    """``fig.to_dict()`` without the deep copy, for a graph_objects figure without animation frames.

    Anything else (a figure with frames, a plain dict) goes through plotly's own conversion,
    which also validates a dict.
    """
    if isinstance(fig, BaseFigure) and not fig._frame_objs:
        return {"data": [typed_arrays(trace) for trace in fig._data], "layout": typed_arrays(fig._layout)}
    return validate_coerce_fig_to_dict(fig, True)


def typed_arrays(obj: Any) -> Any:
    """A copy of ``obj`` converted as ``_plotly_utils.utils.convert_to_base64`` converts in place.

    The same rule: a homogeneous (numeric) array that is a dict value, outside the keys plotly
    skips, becomes a typed-array spec; dicts, lists and tuples are walked (an array directly in
    a list stays an array, as there); any other value is shared, not copied.
    """
    if isinstance(obj, dict):
        out = {}
        for key, value in obj.items():
            if is_skipped_key(key):
                out[key] = value
            elif is_homogeneous_array(value):
                out[key] = to_typed_array_spec(value)
            else:
                out[key] = typed_arrays(value)
        return out
    if isinstance(obj, list):
        return [typed_arrays(v) for v in obj]
    if isinstance(obj, tuple):
        return tuple(typed_arrays(v) for v in obj)
    return obj
