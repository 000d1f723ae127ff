"""roadscene2vec: road scene-graphs for autonomous-vehicle research.

The Python API is imported on first use, so ``import roadscene2vec`` stays light::

    import roadscene2vec as rs2v
    clip = rs2v.read_clip("data/3_highway-lanechange")
    graphs = rs2v.extract(clip)                  # default preset
    model = rs2v.load_model("runs/risk/best")    # a checkpoint folder
    result = model.predict(clip)                 # risk, per-frame probabilities, attention, embeddings
    rs2v.draw(graphs.frame(10))                  # a picture, inline in Jupyter

``rs2v.extract`` is the function; the sub-package of the same name stays importable by its
dotted path (``from roadscene2vec.extract import GraphExtractor``), see ``util.lazy``.
"""

from roadscene2vec.util.lazy import lazy_exports

__version__ = "0.1.0"

_API = ("ClipScene", "FrameScene", "Model", "Picture", "Prediction", "draw", "extract", "load_dataset",
        "load_model", "open_store", "read_clip")

__all__ = ["__version__", *_API]

lazy_exports(__name__, {name: "roadscene2vec.api" for name in _API})
