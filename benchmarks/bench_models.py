"""Model benchmark: batched MRGCN training and streaming prediction, each against a baseline.

Synthetic clips (no data needed): ~15 nodes and ~40 edges per frame, 12 relations, ~20 frames
per clip, one-hot node kinds plus kinematic columns. Every figure is printed next to a baseline
measured in the same run on the same machine, as a ratio:

* training (2 threads, forward + backward + Adam, batches of 32 clips): all frames of a batch in
  one PyG batch and one packed LSTM call, against the original's loop that runs the clips of a
  step through the model one at a time (with our convolution, and with the original's default
  ``FastRGCNConv``), and against the same batched model built on PyG's ``RGCNConv``, which loops
  over the relations in Python;
* the original (with ``--original PATH``, an export of AICPS/roadscene2vec outside this
  repository, never part of it, and ``--original-python``, an interpreter with this project's
  torch/PyG plus ``pytorch-nlp==0.5.0``; the export's ``rgcn_sag_pooling.py`` must import
  ``topk``/``filter_adj`` from where PyG 2.8 keeps them): its ``MRGCN`` and its training loop
  (every clip of a step through the model on its own, as its ``scenegraph_trainer.train()``)
  on the same clips, in its own process with ``PYTHONPATH=PATH`` and the same thread count; both its default
  ``FastRGCNConv`` and ``RGCNConv``, with its per-clip PyG collation inside the loop as it is
  written and with the clips collated beforehand (like for like with ours);
* streaming (1 thread, eval): one ``StreamingPredictor.step`` per frame, against re-running the
  batch path over the clip so far at every frame, and against PyG's ``RGCNConv`` in the step.

Collating our batches (the data pipeline's job) is done before the clock starts. Every figure
is printed with the load average and, for training, the ratio by CPU time (``process_time``),
which other processes on a shared machine disturb less than wall time.

Run: ``.venv/bin/python benchmarks/bench_models.py`` (about a minute; ``--quick`` for a
smaller dataset), or ``... --original /tmp/orig --original-python /tmp/orig-venv/bin/python``.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import torch
from torch_geometric.nn import RGCNConv

from roadscene2vec.models import MRGCN, StreamingPredictor
from roadscene2vec.util.heap import kept_memory

NUM_KINDS = 9
NUM_KINEMATIC = 6
NUM_FEATURES = NUM_KINDS + NUM_KINEMATIC
NUM_RELATIONS = 12
#: Issue 11's targets: training graphs/s at 2 threads, times the original's loop, streaming ms/frame.
TARGET_TRAIN_GRAPHS_PER_S = 10000.0
TARGET_ORIGINAL_RATIO = 10.0
TARGET_STREAM_MS = 1.0


def make_frame(gen: torch.Generator, num_nodes: int, num_edges: int):
    kinds = torch.randint(0, NUM_KINDS, (num_nodes,), generator=gen)
    x = torch.cat(
        [
            torch.nn.functional.one_hot(kinds, NUM_KINDS).float(),
            torch.randn(num_nodes, NUM_KINEMATIC, generator=gen),
        ],
        dim=1,
    )
    edge_index = torch.randint(0, num_nodes, (2, num_edges), generator=gen)
    edge_type = torch.randint(0, NUM_RELATIONS, (num_edges,), generator=gen)
    return x, edge_index, edge_type


def make_dataset(num_clips: int, seed: int = 0):
    gen = torch.Generator().manual_seed(seed)
    rng = random.Random(seed)
    clips = []
    for _ in range(num_clips):
        frames = []
        for _ in range(rng.randint(18, 22)):
            n = rng.randint(12, 18)
            frames.append(make_frame(gen, n, rng.randint(2 * n, 3 * n)))
        clips.append((frames, rng.randint(0, 1)))
    return clips


def collate(clips):
    """All frames of all clips in one batch (as the data pipeline's collate does)."""
    xs, edges, types, batch, frame_clip, frame_labels, labels = [], [], [], [], [], [], []
    offset = graph = 0
    for c, (frames, label) in enumerate(clips):
        for x, edge_index, edge_type in frames:
            xs.append(x)
            edges.append(edge_index + offset)
            types.append(edge_type)
            batch.append(torch.full((x.size(0),), graph, dtype=torch.long))
            offset += x.size(0)
            graph += 1
        frame_clip += [c] * len(frames)
        frame_labels += [label] * len(frames)
        labels.append(label)
    args = (
        torch.cat(xs),
        torch.cat(edges, 1),
        torch.cat(types),
        torch.cat(batch),
        torch.tensor(frame_clip),
        len(clips),
    )
    return args, torch.tensor(labels), torch.tensor(frame_labels)


def num_graphs(clips) -> int:
    return sum(len(frames) for frames, _ in clips)


def build(temporal: str = "lstm_attn", conv: str = "rgcn", pyg_rgcn: bool = False) -> MRGCN:
    torch.manual_seed(0)
    model = MRGCN(NUM_FEATURES, NUM_RELATIONS, temporal=temporal, conv=conv)
    if pyg_rgcn:  # same weights, PyG's per-relation loop in every relational convolution
        for i, layer in enumerate(model.convs):
            ref = RGCNConv(layer.in_channels, layer.out_channels, NUM_RELATIONS)
            ref.load_state_dict(layer.state_dict())
            model.convs[i] = ref
        ref = RGCNConv(model.pool.scorer.in_channels, 1, NUM_RELATIONS)
        ref.load_state_dict(model.pool.scorer.state_dict())
        model.pool.scorer = ref
    return model


def train_steps(model, batches, per_clip: bool) -> tuple[float, float]:
    """(wall, CPU) seconds of forward + backward + Adam over ``batches``; ``per_clip``: clips one at a time.

    Freed memory is kept in the process as during a fit of this library (``train.runtime.run_settings``
    enters ``util.heap.kept_memory``); the original runs in its own process as it is.
    """
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-4, weight_decay=5e-4)
    loss_fn = torch.nn.CrossEntropyLoss()
    model.train()
    with kept_memory():
        start, cpu = time.perf_counter(), time.process_time()
        for item in batches:
            optimizer.zero_grad()
            if per_clip:  # the original: every clip of the step through the model on its own
                logits = torch.cat([model(*args).logits for args, _, _ in item])
                labels = torch.cat([labels for _, labels, _ in item])
            else:
                args, labels, _ = item
                logits = model(*args).logits
            loss_fn(logits, labels).backward()
            optimizer.step()
        return time.perf_counter() - start, time.process_time() - cpu


def best_rate(model, batches, graphs: int, per_clip: bool, repeats: int) -> tuple[float, float, float]:
    """(graphs/s, wall seconds, CPU seconds) of the fastest of ``repeats`` passes, after one warm-up step.

    The best pass is the least disturbed by other processes on a shared machine (wall and CPU
    minimum taken separately).
    """
    train_steps(model, batches[:1], per_clip)
    runs = [train_steps(model, batches, per_clip) for _ in range(repeats)]
    seconds = min(wall for wall, _ in runs)
    return graphs / seconds, seconds, min(cpu for _, cpu in runs)


def load_average() -> str:
    """The 1-, 5- and 15-minute load averages, e.g. ``"load 0.41 0.29 0.12"``."""
    return "load " + " ".join(f"{v:.2f}" for v in os.getloadavg())


def bench_training(
    dataset, batch_clips: int, baseline_clips: int, fast_clips: int, repeats: int, original: dict | None
) -> None:
    torch.set_num_threads(2)
    order = list(range(len(dataset)))
    random.Random(1).shuffle(order)
    chunks = [[dataset[i] for i in order[s : s + batch_clips]] for s in range(0, len(order), batch_clips)]
    batches = [collate(chunk) for chunk in chunks]
    graphs = num_graphs(dataset)

    def subset(limit, per_clip):
        used = chunks[: max(1, limit // batch_clips)]
        items = (
            [[collate([clip]) for clip in chunk] for chunk in used]
            if per_clip
            else [collate(c) for c in used]
        )
        return items, sum(num_graphs(c) for c in used)

    load_before = load_average()
    batched, epoch_s, epoch_cpu = best_rate(build(), batches, graphs, per_clip=False, repeats=repeats)
    pyg_batches, pyg_graphs = subset(baseline_clips, per_clip=False)
    pyg_rate, _, _ = best_rate(build(pyg_rgcn=True), pyg_batches, pyg_graphs, per_clip=False, repeats=repeats)
    loop_batches, loop_graphs = subset(baseline_clips, per_clip=True)
    loop_rate, _, _ = best_rate(build(), loop_batches, loop_graphs, per_clip=True, repeats=repeats)
    fast_batches, fast_graphs = subset(fast_clips, per_clip=True)
    fast_rate, _, _ = best_rate(
        build(conv="fast_rgcn"), fast_batches, fast_graphs, per_clip=True, repeats=max(1, repeats - 1)
    )

    print(
        f"training: MRGCN 2x64 rgcn + SAGPool 0.5 + add + lstm_attn, {len(dataset)} clips, {graphs} graphs,"
    )
    print(
        f"  batches of {batch_clips} clips, forward + backward + Adam, {torch.get_num_threads()} threads, "
        f"best of {repeats} passes ({load_before} before)"
    )
    print(
        f"  batched (this library)                 {batched:9.0f} graphs/s   epoch {epoch_s:6.2f} s"
        f" ({graphs / epoch_cpu:.0f} graphs per CPU-s)"
    )
    print(
        f"  batched, PyG RGCNConv relation loop    {pyg_rate:9.0f} graphs/s   x{batched / pyg_rate:5.1f} faster"
    )
    print(
        f"  one clip at a time (original loop)     {loop_rate:9.0f} graphs/s   x{batched / loop_rate:5.1f} faster"
        f"   (epoch ~{graphs / loop_rate:6.1f} s)"
    )
    print(
        f"  one clip at a time + FastRGCNConv      {fast_rate:9.0f} graphs/s   x{batched / fast_rate:5.1f} faster"
        f"   (epoch ~{graphs / fast_rate:6.1f} s)"
    )
    verdict = "met" if batched >= TARGET_TRAIN_GRAPHS_PER_S else "NOT met"
    print(f"  target >= {TARGET_TRAIN_GRAPHS_PER_S:.0f} graphs/s: {verdict} ({load_average()} after)")
    if original is not None:
        bench_original(chunks[: max(1, baseline_clips // batch_clips)], repeats, original)


#: Runs in the original's own process (``PYTHONPATH`` = its export): its MRGCN and its training
#: loop over the clips written by :func:`write_clips`; prints one JSON line.
ORIGINAL = r"""
import json, sys, time, types
import numpy as np, torch
from torch_geometric.data import Data
from torch_geometric.loader import DataLoader
import roadscene2vec
from roadscene2vec.learning.model.mrgcn import MRGCN
path, conv_type, repeats = sys.argv[1], sys.argv[2], int(sys.argv[3])
torch.set_num_threads(int(sys.argv[4]))
d = np.load(path)
x, ei, et = (torch.from_numpy(d[k]) for k in ("x", "edge_index", "edge_type"))
nptr, eptr, fptr, bptr, labels = (d[k].tolist() for k in ("node_ptr", "edge_ptr", "frame_ptr", "batch_ptr", "labels"))
clips = []
for c, label in enumerate(labels):
    frames = [{"node_features": x[nptr[f]:nptr[f + 1]], "edge_index": ei[:, eptr[f]:eptr[f + 1]] - nptr[f],
               "edge_attr": et[eptr[f]:eptr[f + 1]]} for f in range(fptr[c], fptr[c + 1])]
    clips.append({"sequence": frames, "label": label})
batches = [clips[bptr[i]:bptr[i + 1]] for i in range(len(bptr) - 1)]
conf = types.SimpleNamespace(model_configuration=dict(
    num_of_classes=x.shape[1], num_relations=int(d["num_relations"]), nclass=2, num_layers=2, hidden_dim=64,
    layer_spec=None, lstm_input_dim=50, lstm_output_dim=20, conv_type=conv_type, activation="relu",
    pooling_type="sagpool", readout_type="add", temporal_type="lstm_attn", dropout=0.1, pooling_ratio=0.5,
    device="cpu"))
torch.manual_seed(0)
model = MRGCN(conf)
optimizer = torch.optim.Adam(model.parameters(), lr=1e-4, weight_decay=5e-4)
loss_func = torch.nn.CrossEntropyLoss()

def collate_clip(sequence):  # the original's per-clip collation inside its train() loop
    graphs = [Data(x=g["node_features"], edge_index=g["edge_index"], edge_attr=g["edge_attr"]) for g in sequence]
    return next(iter(DataLoader(graphs, batch_size=len(graphs))))

def epoch(batches, collated):
    start, cpu = time.perf_counter(), time.process_time()
    for data_list in batches:  # as scenegraph_trainer.train(): clips of a step one at a time
        model.train()
        optimizer.zero_grad()
        labels, outputs = torch.empty(0).long(), torch.empty(0, 2)
        for item in data_list:
            seq, label = item if collated else (collate_clip(item["sequence"]), item["label"])
            output, _ = model.forward(seq.x, seq.edge_index, seq.edge_attr, seq.batch)
            labels = torch.cat([labels, torch.LongTensor([label])], dim=0)
            outputs = torch.cat([outputs, output.view(-1, 2)], dim=0)
        loss_func(outputs, labels).backward()
        optimizer.step()
    return time.perf_counter() - start, time.process_time() - cpu

pre = [[(collate_clip(c["sequence"]), c["label"]) for c in b] for b in batches]
epoch(batches[:1], False)
result = {"graphs": fptr[-1], "module": roadscene2vec.__file__}
for name, items, collated in (("as_written", batches, False), ("collated", pre, True)):
    runs = [epoch(items, collated) for _ in range(repeats)]
    result[name] = {"s": min(r[0] for r in runs), "cpu_s": min(r[1] for r in runs)}
print(json.dumps(result))
"""


def write_clips(path: Path, chunks) -> int:
    """Write the clips of ``chunks`` (batches of clips) as flat arrays to an ``.npz``; returns graphs."""
    xs, edges, types, node_ptr, edge_ptr, frame_ptr, labels, batch_ptr = [], [], [], [0], [0], [0], [], [0]
    for chunk in chunks:
        for frames, label in chunk:
            for x, edge_index, edge_type in frames:
                xs.append(x.numpy())
                edges.append(edge_index.numpy() + node_ptr[-1])
                types.append(edge_type.numpy())
                node_ptr.append(node_ptr[-1] + x.size(0))
                edge_ptr.append(edge_ptr[-1] + edge_index.size(1))
            frame_ptr.append(frame_ptr[-1] + len(frames))
            labels.append(label)
        batch_ptr.append(len(labels))
    np.savez(
        path, x=np.concatenate(xs), edge_index=np.concatenate(edges, 1), edge_type=np.concatenate(types),
        node_ptr=np.array(node_ptr), edge_ptr=np.array(edge_ptr), frame_ptr=np.array(frame_ptr),
        labels=np.array(labels), batch_ptr=np.array(batch_ptr), num_relations=np.array(NUM_RELATIONS),
    )  # fmt: skip
    return frame_ptr[-1]


def bench_original(chunks, repeats: int, original: dict) -> None:
    """The original's MRGCN training loop on ``chunks`` in its own process, against ours on the same."""
    threads = torch.get_num_threads()
    batches = [collate(chunk) for chunk in chunks]
    with tempfile.TemporaryDirectory(prefix="rs2v-bench-models-") as work:
        path = Path(work) / "clips.npz"
        graphs = write_clips(path, chunks)
        env = {**os.environ, "PYTHONPATH": str(original["path"]), "OMP_NUM_THREADS": str(threads)}
        print(f"original (its own process, {original['path']}), {len(chunks)} steps of {len(chunks[0])} clips, "
              f"{graphs} graphs, {threads} threads, best of {repeats}:")  # fmt: skip
        for conv in ("FastRGCNConv", "RGCNConv"):
            load_before = load_average()
            ours, ours_s, ours_cpu = best_rate(build(), batches, graphs, per_clip=False, repeats=repeats)
            done = subprocess.run(
                [original["python"], "-c", ORIGINAL, str(path), conv, str(repeats), str(threads)],
                env=env, capture_output=True, text=True, check=True, cwd=work,
            )  # fmt: skip
            result = json.loads(done.stdout.strip().splitlines()[-1])
            if not result["module"].startswith(str(original["path"])):
                raise RuntimeError(f"the original run imported {result['module']}, not {original['path']}")
            for name, label in (("collated", "clips collated before"), ("as_written", "as written")):
                orig = result[name]
                print(
                    f"  {conv:12s} {label:22s} {graphs / orig['s']:7.0f} graphs/s; ours x{orig['s'] / ours_s:5.1f} "
                    f"by wall time, x{orig['cpu_s'] / ours_cpu:5.1f} by CPU time"
                )
            print(f"  (ours on the same clips {ours:7.0f} graphs/s; {load_before} before, {load_average()} after)")
    print(f"  target: ours >= {TARGET_ORIGINAL_RATIO:.0f}x the original's loop")


def step_times(predictor, frames, repeats: int) -> list[float]:
    times = []
    for _ in range(repeats):
        predictor.reset()
        for frame in frames:
            start = time.perf_counter()
            predictor.step(*frame)
            times.append(time.perf_counter() - start)
    return times


def prefix_times(model, frames, repeats: int) -> list[float]:
    """Without state: run the batch path over the clip so far at every new frame."""
    model.eval()
    times = []
    for _ in range(repeats):
        for t in range(1, len(frames) + 1):
            start = time.perf_counter()
            with torch.inference_mode():
                args, _, _ = collate([(frames[:t], 0)])
                model(*args).logits[-1].softmax(-1)[1].item()
            times.append(time.perf_counter() - start)
    return times


def bench_streaming(repeats: int) -> None:
    torch.set_num_threads(1)
    gen = torch.Generator().manual_seed(5)
    frames = [make_frame(gen, 15, 40) for _ in range(20)]
    model = build(temporal="lstm_seq")
    predictor = StreamingPredictor(model)
    step_times(predictor, frames, 3)  # warm-up
    ours = step_times(predictor, frames, repeats)
    pyg = step_times(
        StreamingPredictor(build(temporal="lstm_seq", pyg_rgcn=True)), frames, max(5, repeats // 5)
    )
    prefix = prefix_times(model, frames, max(3, repeats // 10))
    med, p95 = statistics.median(ours) * 1e3, statistics.quantiles(ours, n=20)[-1] * 1e3
    pyg_med, prefix_med = statistics.median(pyg) * 1e3, statistics.median(prefix) * 1e3
    print("streaming: MRGCN 2x64 rgcn + SAGPool 0.5 + lstm_seq, 15 nodes / 40 edges per frame, 1 thread")
    print(f"  StreamingPredictor.step                {med:7.3f} ms/frame median, {p95:.3f} ms p95")
    print(
        f"  step with PyG RGCNConv relation loop   {pyg_med:7.3f} ms/frame        x{pyg_med / med:5.1f} slower"
    )
    print(
        f"  batch path over the clip so far        {prefix_med:7.3f} ms/frame        x{prefix_med / med:5.1f} slower"
    )
    verdict = "met" if med <= TARGET_STREAM_MS else "NOT met"
    print(f"  target <= {TARGET_STREAM_MS} ms/frame: {verdict}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", type=int, default=1000, help="clips in the training set")
    parser.add_argument("--batch-clips", type=int, default=32, help="clips per optimizer step")
    parser.add_argument("--baseline-clips", type=int, default=64, help="clips for the slower baselines")
    parser.add_argument("--fast-clips", type=int, default=32, help="clips for the FastRGCNConv baseline")
    parser.add_argument("--stream-repeats", type=int, default=50, help="passes over a 20-frame clip")
    parser.add_argument("--repeats", type=int, default=3, help="timed passes per training figure (best kept)")
    parser.add_argument("--quick", action="store_true", help="200 clips and fewer repeats")
    parser.add_argument(
        "--original", type=Path, help="export of the original AICPS/roadscene2vec (skip its figures if absent)"
    )
    parser.add_argument(
        "--original-python", default=sys.executable, help="interpreter for the original (needs pytorch-nlp)"
    )
    args = parser.parse_args()
    if args.quick:
        args.clips, args.stream_repeats, args.repeats = 200, 10, 1
    original = None
    if args.original is not None:
        original = {"path": args.original.resolve(), "python": args.original_python}
    bench_training(
        make_dataset(args.clips), args.batch_clips, args.baseline_clips, args.fast_clips, args.repeats, original
    )
    bench_streaming(args.stream_repeats)


if __name__ == "__main__":
    main()
