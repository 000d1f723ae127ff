"""One DDP rank started by :func:`roadscene2vec.train.distributed.launch_fit`.

``python -m roadscene2vec.train.ddp_worker SPEC.json``: reads the launcher's spec (config, store,
split as clip ids, output folder), runs ``fit`` as this rank of the process group (the rank and
the rendezvous come from the environment the launcher set), and on rank 0 writes the result JSON
the launcher reads back. A module of its own: ``fit`` imports ``distributed``, this imports both.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from roadscene2vec.errors import ConfigError
from roadscene2vec.train import distributed as dist


def _split_from_ids(ids: dict[str, list[str]], clip_ids: list[str], source: str):
    """The :class:`Split` of clip ids over this rank's loaded clips (every rank loads the same store)."""
    from roadscene2vec.train.split import Split

    position = {c: i for i, c in enumerate(clip_ids)}
    missing = [c for part in ids.values() for c in part if c not in position]
    if missing:
        raise ConfigError(f"{source}: split: clips {missing[:5]} are not in the store as loaded by this rank")
    return Split(*(np.asarray([position[c] for c in ids[k]], dtype=np.int64) for k in ("train", "val", "test")))


def worker_main(spec_path: str) -> int:
    """One rank: read the spec, run ``fit`` in this process group, rank 0 writes the result."""
    from roadscene2vec.train.config import validate_config
    from roadscene2vec.train.data import load_clip_data
    from roadscene2vec.train.fit import fit
    from roadscene2vec.util.atomic import write_json

    spec = json.loads(Path(spec_path).read_text(encoding="utf-8"))
    if spec.get("format") != dist.SPEC_FORMAT:
        raise ConfigError(f"{spec_path}: not a DDP spec (format {spec.get('format')!r})")
    config = validate_config(spec["config"], f"{spec_path}: config")
    data = load_clip_data(spec["store"], config)
    split = None if spec["split"] is None else _split_from_ids(spec["split"], data.clip_ids, spec_path)
    result = fit(config, output_dir=spec["output_dir"], data=data, split=split, resume=spec["resume"],
                 run_name=spec["run_name"], write_report_files=spec["write_report_files"])
    if result is not None:
        write_json(spec["result"], dist.result_to_json(result))
    return 0


if __name__ == "__main__":
    sys.exit(worker_main(sys.argv[1]))
