"""Dataset folder -> store: the extraction stage above ``sources``, ``extract`` and ``store``.

It reads clip folders (a :class:`~.reader.ClipReader`), extracts their graphs with an
:class:`~roadscene2vec.extract.ExtractionConfig`, and writes them through the store's public
API, in this process, in worker processes or on Dask (:mod:`.pipeline`, :mod:`.work`); and
re-extracts a store from its raw-frames tables (:mod:`.reextract`).
"""

from roadscene2vec.ingest.options import ExtractionFailedError, ExtractOptions, ExtractReport
from roadscene2vec.ingest.pipeline import extract_dataset, list_clip_folders
from roadscene2vec.ingest.reader import ClipReader, ExtractorFactory
from roadscene2vec.ingest.reextract import reextract_store
from roadscene2vec.ingest.work import ExtractionOutcome, process_folder

__all__ = [
    "ClipReader",
    "ExtractOptions",
    "ExtractReport",
    "ExtractionFailedError",
    "ExtractionOutcome",
    "ExtractorFactory",
    "extract_dataset",
    "list_clip_folders",
    "process_folder",
    "reextract_store",
]
