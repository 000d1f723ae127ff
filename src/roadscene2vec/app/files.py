"""File responses of the app with an explicit content type (the front end and the data files).

Its own module so that the routes (:mod:`.routes`) and the server (:mod:`.server`, which builds
the routes) both use it without importing each other.
"""

from __future__ import annotations

from pathlib import Path

#: Content type by file suffix; anything else is served as ``application/octet-stream``.
CONTENT_TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
          ".css": "text/css; charset=utf-8", ".svg": "image/svg+xml", ".png": "image/png", ".jpg": "image/jpeg",
          ".jpeg": "image/jpeg", ".json": "application/json", ".txt": "text/plain; charset=utf-8"}


def file_response(path: Path):
    """A file with its content type (``nosniff``)."""
    from fastapi.responses import FileResponse

    return FileResponse(path, media_type=CONTENT_TYPES.get(path.suffix.lower(), "application/octet-stream"),
                        headers={"X-Content-Type-Options": "nosniff"})
