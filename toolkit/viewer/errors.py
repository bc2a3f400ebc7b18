"""The viewer's exception."""

from __future__ import annotations

from ..exceptions import ToolkitError


class ViewerError(ToolkitError):
    """The viewer cannot be shown: bad host, missing meshes, server failure."""
