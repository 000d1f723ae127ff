"""Browser app over a dataset, its store and a checkpoint (``rs2v app``; extra ``roadscene2vec[web]``).

Pages: the clips table, the clip player (dash-cam, bird's-eye, boxes, scene graph, timeline),
the annotator (ratings per labeller in SQLite, ignore, non-destructive trim), the bird's-eye
calibration and the model view. The front end is plain ES modules under ``app/static``.
"""

from roadscene2vec.app.config import AppConfig, is_loopback

__all__ = ["AppConfig", "create_app", "is_loopback"]


def create_app(config: AppConfig):
    """The FastAPI application for ``config`` (see :func:`roadscene2vec.app.server.create_app`)."""
    from roadscene2vec.app.server import create_app as _create

    return _create(config)
