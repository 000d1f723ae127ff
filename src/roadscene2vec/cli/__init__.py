"""Command-line interface (`rs2v` / `roadscene2vec`): thin wrappers over the library."""
