"""Imported first by this package's ``__init__``: PyG, without its import-time ``FutureWarning``."""

from roadscene2vec.util.quiet import import_pyg

import_pyg()
